"""Optimal Latin hypercube: Latin property, determinism, better than random; DOE chunks."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.analysis.sampling import (
    _anneal,
    _anneal_setup,
    _seed,
    anneal,
    chunk_rows,
    design_metrics,
    gather_chunks,
    optimal_lhs,
    random_lhs,
)
from gearwalk.core.bounds import Bounds
from gearwalk.io import ResultFileError, write_parquet

RANGES = {"K_p": [10.0, 2000.0], "K_I": [0.0, 3000.0], "P_0": [0.0, 2.0]}


def test_every_column_is_latin():
    d = optimal_lhs(RANGES, 50, seed=4, iterations=5000)
    levels = (np.arange(50) + 0.5) / 50
    for k in range(d.unit.shape[1]):
        assert np.allclose(np.sort(d.unit[:, k]), levels)
    assert list(d.samples.columns) == ["sample_id", "K_I", "K_p", "P_0"]  # sorted by name
    assert d.bounds == Bounds.from_dict(RANGES, sort=True)
    assert np.allclose(d.samples[list(d.bounds.names)].to_numpy(), d.bounds.from_unit(d.unit))


def test_same_seed_same_design_other_seed_other_design():
    a = optimal_lhs(RANGES, 30, seed=1, iterations=3000)
    b = optimal_lhs(dict(reversed(list(RANGES.items()))), 30, seed=1, iterations=3000)
    c = optimal_lhs(RANGES, 30, seed=2, iterations=3000)
    assert a.samples.equals(b.samples)  # the mapping's order does not matter
    assert not a.samples.equals(c.samples)


def test_annealing_beats_the_random_start():
    d = optimal_lhs(RANGES, 60, seed=3, iterations=20000)
    assert d.metrics["min_distance"] > 1.5 * d.reference["min_distance"]
    assert d.metrics["phi_p"] < d.reference["phi_p"]
    # the reference is the plain random LHS of the same seed
    assert design_metrics(random_lhs(60, 3, 3)) == d.reference


def test_design_metrics_by_hand():
    # four points of a 2-D design; the distances, phi_p and Hickernell's centred L2
    # discrepancy (squared, as scipy's qmc.discrepancy gives it) written out independently
    X = np.array([[0.1, 0.2], [0.6, 0.2], [0.1, 0.8], [0.9, 0.9]])
    n, d = X.shape
    dist = [float(np.hypot(*(X[i] - X[j]))) for i in range(n) for j in range(i + 1, n)]
    assert min(dist) == pytest.approx(0.5)  # the pair (0, 1): adjacent rows count too
    c = abs(X - 0.5)
    cd2 = ((13.0 / 12.0) ** d
           - 2.0 / n * sum(np.prod(1 + 0.5 * c[i] - 0.5 * c[i] ** 2) for i in range(n))
           + sum(np.prod(1 + 0.5 * c[i] + 0.5 * c[j] - 0.5 * abs(X[i] - X[j]))
                 for i in range(n) for j in range(n)) / n**2)
    for p in (2.0, 7.0, 50.0):
        m = design_metrics(X, p=p)
        assert m["min_distance"] == pytest.approx(0.5, rel=1e-15)
        assert m["phi_p"] == pytest.approx(sum(x ** -p for x in dist) ** (1.0 / p), rel=1e-12)
        assert m["p"] == p
        assert m["centred_discrepancy"] == pytest.approx(cd2, rel=1e-12)
    assert design_metrics(X)["p"] == 50.0


def test_anneal_is_its_moves_from_the_start_temperature_in_any_number_of_slices():
    # anneal() = `iterations` moves of _anneal from temperature t0 * phi_p(start), one seeded
    # random stream, however many slices it reports progress in; it returns the best design's
    # phi_p (exponent p = 2q) and leaves that design in X
    X0 = random_lhs(15, 3, 4)
    q, iterations, t0, cooling = 10, 1003, 1.0e-2, 0.999
    ref = X0.copy()
    _seed(4)
    D2, T, S = _anneal_setup(ref, q)
    phi0 = S ** (1.0 / (2 * q))
    best = ref.copy()
    _, _, best_phi = _anneal(ref, D2, T, S, q, iterations, t0 * phi0, cooling, best, phi0)
    for slices in (1, 7, 20):
        X = X0.copy()
        phi = anneal(X, q, iterations, t0, cooling, 4, slices=slices)
        assert np.array_equal(X, best) and phi == best_phi, slices
    assert phi == pytest.approx(design_metrics(X, p=2 * q)["phi_p"], rel=1e-9)
    assert phi < phi0 == pytest.approx(design_metrics(X0, p=2 * q)["phi_p"], rel=1e-9)
    # the start temperature matters at this size: t0 / phi_p(start) gives another design
    other, b = X0.copy(), X0.copy()
    _seed(4)
    D2, T, S = _anneal_setup(other, q)
    _anneal(other, D2, T, S, q, iterations, t0 / phi0, cooling, b, phi0)
    assert not np.array_equal(b, best)


def test_the_seeded_design_is_pinned():
    # the study's DOE seed: a change of the annealing's exponent, temperature, cooling, move
    # count or seeding changes the published design; this one must then change on purpose
    d = optimal_lhs(RANGES, 12, seed=2024, iterations=3000)
    levels = np.floor(d.unit * 12).astype(int).T.tolist()
    assert levels == [[2, 11, 5, 1, 7, 8, 10, 4, 3, 0, 6, 9],  # K_I
                      [11, 8, 4, 1, 9, 0, 5, 10, 2, 7, 6, 3],  # K_p
                      [3, 4, 11, 8, 0, 6, 9, 10, 2, 7, 5, 1]]  # P_0
    # the metrics are the design's own and the ratio is to the random start's distance
    assert d.metrics == {**design_metrics(d.unit), "iterations": 3000,
                         "min_distance_ratio": d.metrics["min_distance"]
                         / d.reference["min_distance"]}
    assert d.metrics["min_distance_ratio"] == pytest.approx(1.6514456, rel=1e-6)


def test_the_default_cooling_ends_at_a_ten_thousandth_and_p_must_be_even():
    kw = dict(seed=3, iterations=400)
    default = optimal_lhs(RANGES, 12, **kw).samples
    assert default.equals(optimal_lhs(RANGES, 12, cooling=1.0e-4 ** (1 / 400), **kw).samples)
    assert not default.equals(optimal_lhs(RANGES, 12, cooling=1.0, **kw).samples)
    assert not default.equals(optimal_lhs(RANGES, 12, p=12, **kw).samples)
    assert len(optimal_lhs(RANGES, 12, p=2, **kw).samples) == 12  # the smallest allowed
    for p in (0, 1, 3, 21):
        with pytest.raises(ValueError, match=f"doe setting 'p': value {p} must be an even "
                                             "integer >= 2"):
            optimal_lhs(RANGES, 12, p=p, **kw)


def test_chunks_partition_the_rows():
    parts = [chunk_rows(11, 3, i) for i in range(3)]
    assert np.array_equal(np.concatenate(parts), np.arange(11))
    with pytest.raises(ValueError, match=r"^chunk 3 is not in 0\.\.2$"):
        chunk_rows(11, 3, 3)
    with pytest.raises(ValueError, match=r"^chunk -1 is not in 0\.\.2$"):
        chunk_rows(11, 3, -1)


def _chunks(tmp_path, samples, chunks=2):
    paths = []
    for i in range(chunks):
        rows = samples.iloc[chunk_rows(len(samples), chunks, i)].reset_index(drop=True)
        out = rows.assign(x_f=1.0, status="ok")
        p = tmp_path / f"chunk_{i}.parquet"
        write_parquet(out, p, metadata={"n_rows": len(out),
                                        "sample_ids": out["sample_id"].tolist()})
        paths.append(p)
    return paths


def test_gather_checks_coverage_and_deletes_a_bad_chunk(tmp_path):
    samples = optimal_lhs(RANGES, 10, seed=1, iterations=100).samples
    paths = _chunks(tmp_path, samples)
    df, metas = gather_chunks(samples, paths)
    assert list(df["sample_id"]) == list(range(10)) and len(metas) == 2
    # the chunks' own columns in sample order, on a fresh index
    assert list(df.columns) == list(pd.read_parquet(paths[0]).columns)
    assert df.index.equals(pd.RangeIndex(10))
    assert [m["sample_ids"] for m in metas] == [list(range(5)), list(range(5, 10))]
    # a chunk holding fewer rows than its metadata says is named and deleted
    short = pd.read_parquet(paths[1]).iloc[:-1]
    write_parquet(short, paths[1], metadata={"n_rows": 5, "sample_ids": list(range(5, 10))})
    with pytest.raises(ResultFileError, match="chunk_1.parquet"):
        gather_chunks(samples, paths)
    assert not paths[1].exists() and paths[0].exists()
    # a chunk made from another design
    paths = _chunks(tmp_path, samples)
    other = optimal_lhs(RANGES, 10, seed=9, iterations=100).samples
    with pytest.raises(ResultFileError, match=r"differ from the samples \(made from another "
                                              r"design\)"):
        gather_chunks(other, paths)
    # chunks that miss samples: each is checked against its own block of the samples
    paths = _chunks(tmp_path, samples.iloc[:8])
    with pytest.raises(ResultFileError, match=r"chunk_0.parquet: holds sample ids \[0, 1, 2\]"
                       r"\.\.\., chunk 0 of 2 is \[0, 1, 2\]"):
        gather_chunks(samples, paths)
    assert not any(p.exists() for p in paths)


@pytest.mark.parametrize("scramble", [True, False])
def test_latin_hypercube_gives_scipys_points(scramble):
    # the identification's screens, the optimisers' starts and group C's design use it in
    # place of scipy.stats.qmc (not imported by those stages): the same points bit for bit,
    # so the seeded studies are those scipy's sampler gave
    from scipy.stats import qmc

    from gearwalk.analysis.sampling import latin_hypercube

    for n in (1, 2, 6, 24, 150):
        for d in (1, 6, 9):
            for seed in (0, 1, 3, 11):
                ours = latin_hypercube(n, d, seed, scramble=scramble)
                theirs = qmc.LatinHypercube(d=d, scramble=scramble, seed=seed).random(n)
                assert ours.shape == (n, d) and np.array_equal(ours, theirs), (n, d, seed)
    u = latin_hypercube(40, 3, 5)
    assert (np.sort(np.floor(u * 40), axis=0) == np.arange(40)[:, None]).all()  # one per cell


def test_gather_names_every_bad_chunk_and_its_fault(tmp_path):
    samples = optimal_lhs(RANGES, 10, seed=1, iterations=100).samples
    paths = _chunks(tmp_path, samples)
    # the right rows, but metadata that records other ids (the count alone would pass)
    df = pd.read_parquet(paths[0])
    write_parquet(df, paths[0], metadata={"n_rows": 5, "sample_ids": [0, 1, 2, 3, 9]})
    # the right rows, metadata that records another count
    df = pd.read_parquet(paths[1])
    write_parquet(df, paths[1], metadata={"n_rows": 6, "sample_ids": list(range(5, 10))})
    with pytest.raises(ResultFileError) as exc:
        gather_chunks(samples, paths)
    msg = str(exc.value)
    assert msg.startswith("DOE chunks failed their checks and were deleted (the next run "
                          "simulates them again):\n  ")
    lines = msg.split("\n  ")[1:]
    assert lines == [f"{paths[0]}: its sample ids are not those its metadata records",
                     f"{paths[1]}: holds 5 rows, its metadata records 6"]
    assert not any(p.exists() for p in paths)
    # a chunk that is missing altogether is a fault of its own, not a crash
    paths = _chunks(tmp_path, samples)
    paths[1].unlink()
    with pytest.raises(ResultFileError, match=r"chunk_1.parquet: no such file"):
        gather_chunks(samples, paths)
    assert paths[0].exists()  # the good chunk is kept
