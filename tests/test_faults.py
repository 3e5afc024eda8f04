"""Faults on disk: checkpoints and JSON results that were corrupted, edited or truncated, and
a DOE chunk replaced by a copy of another (issue 21)."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

import gearwalk as gw
from gearwalk.analysis.optimisation import Problem, references_from
from gearwalk.analysis.pareto import nsga2_constraints, run_nsga2
from gearwalk.analysis.sampling import chunk_rows, gather_chunks
from gearwalk.io import (
    OutputSpec,
    ResultFileError,
    read_json,
    set_job,
    verify_results,
    write_json,
    write_parquet,
)


def test_json_results_round_trip_and_carry_a_digest(tmp_path):
    p = tmp_path / "r.json"
    obj = {"a": np.float64(1.5), "ok": np.bool_(True), "n": np.int64(3), "v": np.arange(3),
           "nested": {"x": [1.0, np.nan]}}
    write_json(obj, p)
    back = read_json(p)
    assert back["ok"] is True and back["n"] == 3 and back["v"] == [0, 1, 2]
    assert back["a"] == 1.5 and np.isnan(back["nested"]["x"][1])
    assert "_gearwalk" in json.loads(p.read_text())  # the provenance block on disk


def test_edited_truncated_and_missing_json_results_are_named(tmp_path):
    p = tmp_path / "optimum.json"
    write_json({"variables": {"K_p": 500.0}, "feasible": True}, p)
    text = p.read_text()
    p.write_text(text.replace("500.0", "501.0"))  # a variable edited by hand
    with pytest.raises(ResultFileError, match=r"optimum.json: content does not match its digest"):
        read_json(p)
    p.write_text(text[: len(text) // 2])  # truncated
    with pytest.raises(ResultFileError, match=r"optimum.json: not valid JSON"):
        read_json(p)
    with pytest.raises(ResultFileError, match=r"nope.json: no such file"):
        read_json(tmp_path / "nope.json")


# the start check looks only at the workflow's own output paths (a few of them here, as the
# workflow's rules declare them), and each result records the job that wrote it
SPECS = [OutputSpec.from_pattern(*s) for s in (
    ("optimise", "optimum", "optimisation/{case}/optimum.json"),
    ("doe_chunk", "chunk", "doe/chunks/chunk_{chunk}.parquet"),
    ("gsa_chunk", "chunk", "gsa/chunks/chunk_{chunk}.parquet"),
    ("nsga2", "front", "pareto/front.parquet"),
    ("robust", "front", "robust/front.parquet"),
    ("robust", "picks", "robust/picks.csv"),
    ("validation", "criteria", "validation/criteria.json"),
)]


@pytest.fixture
def as_job():
    """``as_job(rule, output, path, **wildcards)``: write the next results as that job's."""
    def declare(rule, output, path, params=None, **wildcards):
        set_job(rule, {output: path}, wildcards, params or {})
    yield declare
    set_job(None)


def _write_json(as_job, folder, case, obj):
    path = folder / "optimisation" / case / "optimum.json"
    as_job("optimise", "optimum", path, case=case)
    write_json(obj, path)
    return path


def _write_chunk(as_job, folder, stage, i, df):
    path = folder / stage / "chunks" / f"chunk_{i}.parquet"
    as_job(f"{stage}_chunk", "chunk", path, chunk=str(i))
    write_parquet(df, path)
    return path


def test_workflow_start_deletes_corrupt_json_results_so_they_are_made_again(tmp_path, as_job):
    good = _write_json(as_job, tmp_path, "a", {"x": 1.0})
    bad = _write_json(as_job, tmp_path, "b", {"x": 2.0})
    bad.write_text(bad.read_text().replace("2.0", "3.0"))
    foreign = tmp_path / "optimisation" / "c.json"
    foreign.write_text('{"a user": "file"}')  # not at an output path: left alone
    msgs = verify_results(tmp_path, SPECS)
    assert len(msgs) == 1 and "b/optimum.json" in msgs[0] and "deleted" in msgs[0]
    assert good.exists() and foreign.exists() and not bad.exists()


def test_workflow_start_deletes_damaged_parquet_and_stripped_json_results(tmp_path, as_job):
    # the audit's cases: a Parquet result with a flipped byte or truncated (it was named by the
    # job reading it, never deleted, so every rerun failed); an optimum.json emptied, or with
    # its provenance block removed and a variable edited (trusted before)
    df = pd.DataFrame({"x": np.linspace(0.0, 1.0, 2000), "y": np.arange(2000.0)})
    flipped, truncated, fine = (_write_chunk(as_job, tmp_path, "doe", i, df) for i in range(3))
    raw = bytearray(flipped.read_bytes())
    raw[len(raw) // 3] ^= 0xFF
    flipped.write_bytes(bytes(raw))
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    empty = _write_json(as_job, tmp_path, "opt", {"variables": {"K_p": 500.0}})
    empty.write_text("")
    stripped = _write_json(as_job, tmp_path, "case", {"variables": {"K_p": 500.0}})
    obj = json.loads(stripped.read_text())
    obj.pop("_gearwalk")
    obj["variables"]["K_p"] = 1500.0
    stripped.write_text(json.dumps(obj))
    mine = tmp_path / "notes.json"  # a JSON of the user's own (not at an output path)
    mine.write_text('{"note": 1}')
    msgs = verify_results(tmp_path, SPECS)
    assert len(msgs) == 4, msgs
    for name in ("chunk_0.parquet", "chunk_1.parquet", "opt/optimum.json", "case/optimum.json"):
        assert any(name in m and "deleted, to be made again" in m for m in msgs), name
    assert fine.exists() and mine.exists()
    assert not any(f.exists() for f in (flipped, truncated, empty, stripped))
    # good files are recorded by size and time and not read again until they change
    seen = json.loads((tmp_path / ".verified.json").read_text())
    assert set(seen) == {"doe/chunks/chunk_2.parquet"}
    assert verify_results(tmp_path, SPECS) == []
    fine.write_bytes(fine.read_bytes()[:100])  # changed since: read again, and caught
    assert len(verify_results(tmp_path, SPECS)) == 1 and not fine.exists()


MODEL = gw.resolve({}, "identified")
VARIABLES = {"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "K_D": [0.0, 30.0], "b": [2.0, 1000.0]}


def _problem(refs):
    return Problem(VARIABLES, {**MODEL, "t_max": 30.0}, refs, constraints=nsga2_constraints(1.25))


@pytest.fixture(scope="module")
def refs():
    return references_from("self", gw.criteria(gw.simulate(MODEL, model=None)))


@pytest.mark.parametrize("fault", ["flip", "truncate", "foreign_code", "other_population"])
def test_a_bad_checkpoint_is_discarded_and_the_run_starts_afresh(refs, tmp_path, fault):
    # a run stopped after generation 2 leaves its checkpoint; damaged, it must be reported,
    # deleted and the run started afresh -- ending with the uninterrupted run's front, never
    # resuming into NaNs or a crash (the previous pickled checkpoint did both)
    kw = dict(pop_size=8, generations=4, seed=4, init_spread=0.2)
    center = {"K_p": 55.0, "K_I": 0.0, "K_D": 5.6, "b": 3.6}
    full = run_nsga2(_problem(refs), center, **kw)
    ck = tmp_path / "checkpoint.parquet"
    with pytest.raises(KeyboardInterrupt):
        run_nsga2(_problem(refs), center, checkpoint=ck, stop_after=2, **kw)
    assert ck.exists()
    if fault == "flip":
        raw = bytearray(ck.read_bytes())
        for i in range(64, len(raw) - 64, max(len(raw) // 20, 1)):  # across the pages
            raw[i] ^= 0xFF
        ck.write_bytes(bytes(raw))
    elif fault == "truncate":
        ck.write_bytes(ck.read_bytes()[:200])
    elif fault == "foreign_code":  # a checkpoint stamped by other code or settings
        df = pd.read_parquet(ck)
        write_parquet(df, ck, metadata={"stamp": "0" * 40, "hypervolume": []})
    else:  # a valid file of the right stamp whose evaluations are not this run's
        df = gw.io.read_parquet(ck)
        df["K_p"] = df["K_p"] + 1.0
        write_parquet(df, ck, metadata={k: v for k, v in df.attrs.items()
                                        if k in ("stamp", "hypervolume", "stage")})
    assert len(full.front) >= 2  # a problem with a front to compare
    again = run_nsga2(_problem(refs), center, checkpoint=ck, **kw)
    assert again.resumed_from == 0
    cols = ["K_p", "K_I", "K_D", "b", "x_f", "lambda_max"]
    assert full.front[cols].reset_index(drop=True).equals(again.front[cols].reset_index(drop=True))
    assert not ck.exists()  # a finished run removes its checkpoint


def test_a_doe_chunk_replaced_by_a_copy_of_another_is_deleted(tmp_path):
    samples = pd.DataFrame({"sample_id": np.arange(10), "K_p": np.linspace(10, 100, 10)})
    paths = []
    for i in range(2):
        rows = samples.iloc[chunk_rows(10, 2, i)]
        p = tmp_path / f"chunk_{i}.parquet"
        write_parquet(rows.assign(x_f=1.0, status="ok"), p,
                      metadata={"n_rows": len(rows), "sample_ids": rows["sample_id"].tolist()})
        paths.append(p)
    gather_chunks(samples, paths)  # both good
    shutil.copyfile(paths[0], paths[1])  # a valid file, but chunk 0's
    with pytest.raises(ResultFileError, match="chunk_1.parquet: holds sample ids"):
        gather_chunks(samples, paths)
    assert paths[0].exists() and not paths[1].exists()  # the wrong one goes, to be made again


def test_a_result_copied_over_another_is_deleted_at_workflow_start(tmp_path, as_job):
    # the audit's: a DOE chunk copied over another was deleted by the gather only, and made
    # again only in the next run; each result now records the job that wrote it, wildcards
    # included, and a DOE chunk copied over a GSA chunk (the same last two path parts) is
    # caught by its rule
    chunks = [_write_chunk(as_job, tmp_path, "doe", i, pd.DataFrame({"sample_id": [2 * i]}))
              for i in range(2)]
    gsa = _write_chunk(as_job, tmp_path, "gsa", 0, pd.DataFrame({"sample_id": [7]}))
    a = _write_json(as_job, tmp_path, "a", {"variables": {"K_p": 1.0}})
    b = _write_json(as_job, tmp_path, "b", {"variables": {"K_p": 2.0}})
    assert verify_results(tmp_path, SPECS) == []  # all good, under their own names
    shutil.copyfile(chunks[0], chunks[1])
    shutil.copyfile(a, b)  # the digest holds, the name does not
    shutil.copyfile(chunks[0], gsa)
    msgs = sorted(verify_results(tmp_path, SPECS))
    assert len(msgs) == 3, msgs
    assert "doe/chunks/chunk_1.parquet: holds the result for chunk=0 where the one for " \
        "chunk=1 belongs (a copy of another result): deleted" in msgs[0]
    assert "gsa/chunks/chunk_0.parquet: holds rule doe_chunk's 'chunk' output where rule " \
        "gsa_chunk's 'chunk' output belongs" in msgs[1]
    assert "b/optimum.json: holds the result for case=a where the one for case=b" in msgs[2]
    assert chunks[0].exists() and not chunks[1].exists() and not gsa.exists()
    assert a.exists() and not b.exists()


def test_workflow_start_catches_foreign_parquet_csv_edits_restored_mtimes_and_directories(
        tmp_path, as_job):
    # the second audit's: a pandas-written Parquet in place of a result passed (no name to
    # check); an edited CSV went unnoticed; an edit whose mtime was restored hid behind the
    # cache of files found good; a directory named like a result crashed the check; a dry
    # run deleted what it found
    import os

    from gearwalk.io import write_csv

    df = pd.DataFrame({"x_f": [460.0, 470.0]})
    res = tmp_path / "robust" / "front.parquet"
    as_job("robust", "front", res)
    write_parquet(df, res)
    table = tmp_path / "robust" / "picks.csv"
    as_job("robust", "picks", table)
    write_csv(df, table, index=False)
    opt = _write_json(as_job, tmp_path, "a", {"variables": {"K_p": 1.0}})
    assert verify_results(tmp_path, SPECS) == []
    df.to_parquet(res)  # foreign: no gearwalk metadata
    table.write_text(table.read_text().replace("460", "461"))
    st = opt.stat()
    opt.write_text(opt.read_text().replace('"K_p": 1.0', '"K_p": 2.0'))
    os.utime(opt, ns=(st.st_atime_ns, st.st_mtime_ns))  # same size, same mtime
    msgs = sorted(verify_results(tmp_path, SPECS, delete=False))  # a dry run: says only
    assert len(msgs) == 3 and all("would be deleted" in m for m in msgs), msgs
    assert res.exists() and table.exists() and opt.exists()
    msgs = sorted(verify_results(tmp_path, SPECS))
    assert "optimum.json: content does not match its digest" in msgs[0]
    assert "front.parquet: no gearwalk metadata" in msgs[1]
    assert "picks.csv: content does not match its digest" in msgs[2]
    assert not res.exists() and not table.exists() and not opt.exists()
    (tmp_path / "optimisation" / "u" / "optimum.json").mkdir(parents=True)
    with pytest.raises(ResultFileError, match=r"optimum.json: a directory \(or pipe\) where a "
                                              r"result file belongs"):
        verify_results(tmp_path, SPECS)


def test_the_start_check_never_touches_a_users_own_files(tmp_path, as_job):
    # issue 38: with results_dir "." the start check deleted mydata/flight_test.parquet and
    # notes/summary.json (no gearwalk metadata, no provenance block): only the workflow's
    # output paths are looked at now, whatever a file's name or kind
    mine = tmp_path / "mydata" / "flight_test.parquet"
    mine.parent.mkdir()
    pd.DataFrame({"t": [0.0, 1.0]}).to_parquet(mine)
    notes = tmp_path / "notes" / "summary.json"
    notes.parent.mkdir()
    notes.write_text('{"mine": true}')
    odd = tmp_path / "other" / "criteria.json"  # a result's name, not at its path
    odd.parent.mkdir()
    odd.write_text("{")
    nulled = tmp_path / "mydata" / "null_meta.parquet"  # metadata null: a TypeError before
    pq_write_with_metadata(nulled, b"null")
    assert verify_results(tmp_path, SPECS) == []
    assert mine.exists() and notes.exists() and odd.exists() and nulled.exists()


def pq_write_with_metadata(path, raw: bytes):
    """A Parquet file whose ``gearwalk`` metadata is ``raw`` (e.g. JSON null or a list)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({"x": [1.0, 2.0]}).replace_schema_metadata({b"gearwalk": raw})
    pq.write_table(table, path)


def test_a_result_of_another_kind_or_other_settings_is_made_again(tmp_path, as_job):
    # issue 38: a time series written by `simulate --out` over pareto/front.parquet (its
    # name and digest valid) made fig12 fail on every run with KeyError: 'lambda_max'; a
    # result made with other settings than the config's (after rm -rf .snakemake) was
    # trusted ("Nothing to be done"); metadata that is JSON but no object crashed the check;
    # a CSV whose digest file was deleted was trusted
    from gearwalk.io import params_digests, write_csv

    front = tmp_path / "pareto" / "front.parquet"
    set_job(None)
    write_parquet(gw.simulate().to_frame().iloc[:50], front)  # as simulate --out writes it
    settings = {"generations": 3, "model": {"K_p": 105.0}}
    crit = tmp_path / "validation" / "criteria.json"
    as_job("validation", "criteria", crit, params=settings)
    write_json({"criteria": {"x_f": 465.8}}, crit)
    nulled = tmp_path / "robust" / "front.parquet"
    nulled.parent.mkdir()
    pq_write_with_metadata(nulled, b"[1, 2]")
    table = tmp_path / "robust" / "picks.csv"
    as_job("robust", "picks", table)
    write_csv(pd.DataFrame({"x_f": [460.0]}), table, index=False)
    (tmp_path / "robust" / ".picks.csv.provenance.json").unlink()
    new = {"generations": 4, "model": {"K_p": 110.0}}
    specs = [s if s.rule != "validation" else
             OutputSpec(s.rule, s.output, s.pattern, s.regex, lambda wc: params_digests(new))
             for s in SPECS]
    msgs = sorted(verify_results(tmp_path, specs))
    assert len(msgs) == 4, msgs
    assert "pareto/front.parquet: written outside the workflow (e.g. by python -m gearwalk " \
        "simulate --out" in msgs[0] and "where rule nsga2's 'front' output belongs" in msgs[0]
    assert "robust/front.parquet: its gearwalk metadata is a JSON list, not an object" in msgs[1]
    assert "robust/picks.csv: no provenance beside it" in msgs[2]
    assert "validation/criteria.json: was made with other settings than this config's (the " \
        "config changed rule validation's params: generations, model)" in msgs[3]
    assert not any(f.exists() for f in (front, crit, nulled, table))
    # unchanged settings: good, and remembered as good under them
    as_job("validation", "criteria", crit, params=new)
    write_json({"criteria": {"x_f": 465.8}}, crit)
    assert verify_results(tmp_path, specs) == [] and crit.exists()


def test_a_file_where_a_folder_belongs_or_a_future_date_is_named_not_deleted(tmp_path, as_job):
    # issue 38: a file where the robust/ folder belongs ended in a NotADirectoryError
    # traceback; a result dated in the future made every run fail with Snakemake's clock-skew
    # error, deleting the freshly made chunks
    import os
    import time

    (tmp_path / "robust").write_text("not a folder")
    with pytest.raises(ResultFileError, match=r"robust: a file where the workflow's folder "
                                              r"robust/ belongs"):
        verify_results(tmp_path, SPECS)
    (tmp_path / "robust").unlink()
    crit = tmp_path / "validation" / "criteria.json"
    as_job("validation", "criteria", crit)
    write_json({"criteria": {}}, crit)
    later = time.time() + 3600.0
    os.utime(crit, (later, later))
    with pytest.raises(ResultFileError, match=r"criteria.json \(.*\): modified in the future.*"
                                              r"allowed: files dated now or earlier"):
        verify_results(tmp_path, SPECS)
    assert crit.exists()


