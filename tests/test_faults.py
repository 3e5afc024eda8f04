"""Faults on disk: checkpoints and JSON results that were corrupted, edited or truncated, and
a DOE chunk replaced by a copy of another (issue 21)."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

import gearwalk as gw
from gearwalk.io import ResultFileError, read_json, verify_results, write_json, write_parquet
from gearwalk.optimisation import Problem, references_from
from gearwalk.pareto import nsga2_constraints, run_nsga2
from gearwalk.sampling import chunk_rows, gather_chunks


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


def test_workflow_start_deletes_corrupt_json_results_so_they_are_made_again(tmp_path):
    good, bad, foreign = tmp_path / "a" / "good.json", tmp_path / "b.json", tmp_path / "c.json"
    write_json({"x": 1.0}, good)
    write_json({"x": 2.0}, bad)
    bad.write_text(bad.read_text().replace("2.0", "3.0"))
    foreign.write_text('{"a user": "file"}')  # not one of ours: left alone
    msgs = verify_results(tmp_path)
    assert len(msgs) == 1 and "b.json" in msgs[0] and "deleted" in msgs[0]
    assert good.exists() and foreign.exists() and not bad.exists()


def test_workflow_start_deletes_damaged_parquet_and_stripped_json_results(tmp_path):
    # the audit's cases: a Parquet result with a flipped byte or truncated (it was named by the
    # job reading it, never deleted, so every rerun failed); an optimum.json emptied, or with
    # its provenance block removed and a variable edited (trusted before)
    import pandas as pd

    df = pd.DataFrame({"x": np.linspace(0.0, 1.0, 2000), "y": np.arange(2000.0)})
    flipped, truncated, fine = (tmp_path / f"{n}.parquet" for n in ("flipped", "cut", "fine"))
    for f in (flipped, truncated, fine):
        write_parquet(df, f)
    raw = bytearray(flipped.read_bytes())
    raw[len(raw) // 3] ^= 0xFF
    flipped.write_bytes(bytes(raw))
    truncated.write_bytes(truncated.read_bytes()[: truncated.stat().st_size // 2])
    empty = tmp_path / "opt" / "optimum.json"
    write_json({"variables": {"K_p": 500.0}}, empty)
    empty.write_text("")
    stripped = tmp_path / "case" / "optimum.json"
    write_json({"variables": {"K_p": 500.0}}, stripped)
    obj = json.loads(stripped.read_text())
    obj.pop("_gearwalk")
    obj["variables"]["K_p"] = 1500.0
    stripped.write_text(json.dumps(obj))
    mine = tmp_path / "notes.json"  # a JSON of the user's own (not a result's name)
    mine.write_text('{"note": 1}')
    msgs = verify_results(tmp_path)
    assert len(msgs) == 4, msgs
    for name in ("flipped.parquet", "cut.parquet", "opt/optimum.json", "case/optimum.json"):
        assert any(name in m and "deleted, to be made again" in m for m in msgs), name
    assert fine.exists() and mine.exists()
    assert not any(f.exists() for f in (flipped, truncated, empty, stripped))
    # good files are recorded by size and time and not read again until they change
    seen = json.loads((tmp_path / ".verified.json").read_text())
    assert set(seen) == {"fine.parquet"}
    assert verify_results(tmp_path) == []
    fine.write_bytes(fine.read_bytes()[:100])  # changed since: read again, and caught
    assert len(verify_results(tmp_path)) == 1 and not fine.exists()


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


def test_a_result_copied_over_another_is_deleted_at_workflow_start(tmp_path):
    # the audit's: a DOE chunk copied over another was deleted by the gather only, and made
    # again only in the next run; each result now records the name it was written under
    chunks = tmp_path / "doe" / "chunks"
    for i in range(2):
        write_parquet(pd.DataFrame({"sample_id": [2 * i, 2 * i + 1]}), chunks / f"chunk_{i}.parquet")
    a, b = tmp_path / "opt" / "a" / "optimum.json", tmp_path / "opt" / "b" / "optimum.json"
    write_json({"variables": {"K_p": 1.0}}, a)
    write_json({"variables": {"K_p": 2.0}}, b)
    assert verify_results(tmp_path) == []  # all good, under their own names
    shutil.copyfile(chunks / "chunk_0.parquet", chunks / "chunk_1.parquet")
    shutil.copyfile(a, b)  # the digest holds, the name does not
    msgs = sorted(verify_results(tmp_path))
    assert len(msgs) == 2, msgs
    assert "chunk_1.parquet: holds the result written as 'chunks/chunk_0.parquet' (a copy of " \
        "another result): deleted" in msgs[0]
    assert "b/optimum.json: holds the result written as 'a/optimum.json'" in msgs[1]
    assert (chunks / "chunk_0.parquet").exists() and not (chunks / "chunk_1.parquet").exists()
    assert a.exists() and not b.exists()


def test_workflow_start_catches_foreign_parquet_csv_edits_restored_mtimes_and_directories(
        tmp_path):
    # the second audit's: a pandas-written Parquet in place of a result passed (no name to
    # check); an edited CSV went unnoticed; an edit whose mtime was restored hid behind the
    # cache of files found good; a directory named like a result crashed the check; a dry
    # run deleted what it found
    import os

    from gearwalk.io import write_csv

    df = pd.DataFrame({"x_f": [460.0, 470.0]})
    res = tmp_path / "robust" / "front.parquet"
    write_parquet(df, res)
    table = tmp_path / "robust" / "picks.csv"
    write_csv(df, table, index=False)
    opt = tmp_path / "opt" / "a" / "optimum.json"
    write_json({"variables": {"K_p": 1.0}}, opt)
    assert verify_results(tmp_path) == []
    df.to_parquet(res)  # foreign: no gearwalk metadata
    table.write_text(table.read_text().replace("460", "461"))
    st = opt.stat()
    opt.write_text(opt.read_text().replace('"K_p": 1.0', '"K_p": 2.0'))
    os.utime(opt, ns=(st.st_atime_ns, st.st_mtime_ns))  # same size, same mtime
    msgs = sorted(verify_results(tmp_path, delete=False))  # a dry run: says, deletes nothing
    assert len(msgs) == 3 and all("would be deleted" in m for m in msgs), msgs
    assert res.exists() and table.exists() and opt.exists()
    msgs = sorted(verify_results(tmp_path))
    assert "optimum.json: content does not match its digest" in msgs[0]
    assert "front.parquet: no gearwalk metadata" in msgs[1]
    assert "picks.csv: content does not match its digest" in msgs[2]
    assert not res.exists() and not table.exists() and not opt.exists()
    (tmp_path / "u" / "optimum.json").mkdir(parents=True)
    with pytest.raises(ResultFileError, match=r"optimum.json: a directory \(or pipe\) where a "
                                              r"result file belongs"):
        verify_results(tmp_path)
