"""Optimal Latin hypercube: Latin property, determinism, better than random; DOE chunks."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.bounds import Bounds
from gearwalk.io import ResultFileError, write_parquet
from gearwalk.sampling import chunk_rows, design_metrics, gather_chunks, optimal_lhs, random_lhs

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


def test_chunks_partition_the_rows():
    parts = [chunk_rows(11, 3, i) for i in range(3)]
    assert np.array_equal(np.concatenate(parts), np.arange(11))
    with pytest.raises(ValueError):
        chunk_rows(11, 3, 3)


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
    # a chunk holding fewer rows than its metadata says is named and deleted
    short = pd.read_parquet(paths[1]).iloc[:-1]
    write_parquet(short, paths[1], metadata={"n_rows": 5, "sample_ids": list(range(5, 10))})
    with pytest.raises(ResultFileError, match="chunk_1.parquet"):
        gather_chunks(samples, paths)
    assert not paths[1].exists() and paths[0].exists()
    # a chunk made from another design
    paths = _chunks(tmp_path, samples)
    other = optimal_lhs(RANGES, 10, seed=9, iterations=100).samples
    with pytest.raises(ResultFileError, match="differ from the samples"):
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

    from gearwalk.sampling import latin_hypercube

    for n in (1, 2, 6, 24, 150):
        for d in (1, 6, 9):
            for seed in (0, 1, 3, 11):
                ours = latin_hypercube(n, d, seed, scramble=scramble)
                theirs = qmc.LatinHypercube(d=d, scramble=scramble, seed=seed).random(n)
                assert ours.shape == (n, d) and np.array_equal(ours, theirs), (n, d, seed)
    u = latin_hypercube(40, 3, 5)
    assert (np.sort(np.floor(u * 40), axis=0) == np.arange(40)[:, None]).all()  # one per cell
