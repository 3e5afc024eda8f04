"""Parquet/JSON I/O: metadata, units, atomic writes, corruption detection."""

import numpy as np
import pandas as pd
import pytest

from gearwalk.io import (
    ResultFileError,
    atomic_path,
    read_json,
    read_metadata,
    read_parquet,
    write_json,
    write_parquet,
)


def test_round_trip_with_units_and_metadata(tmp_path):
    df = pd.DataFrame({"x_f": [1.0, 2.0], "K_p": [3.0, 4.0], "status": ["ok", "t_max"],
                       "mine": [1, 2]})
    p = tmp_path / "a.parquet"
    write_parquet(df, p, units={"mine": "kg"}, metadata={"stage": "test"})
    back = read_parquet(p)
    assert back.equals(df)
    meta = read_metadata(p)
    assert meta["units"] == {"x_f": "m", "K_p": "MPa", "status": "-", "mine": "kg"}
    assert meta["stage"] == "test" and back.attrs["stage"] == "test" and meta["version"]


def test_single_byte_flips_never_pass_as_changed_data(tmp_path):
    df = pd.DataFrame({"x_f": np.linspace(400, 500, 50), "sample_id": np.arange(50),
                       "status": ["ok"] * 50})
    p = tmp_path / "c.parquet"
    write_parquet(df, p, metadata={"n_rows": 50})
    data = p.read_bytes()
    rng = np.random.default_rng(1)
    changed = 0
    for _ in range(200):
        b = bytearray(data)
        i = int(rng.integers(len(b)))
        b[i] ^= 1 << int(rng.integers(8))
        q = tmp_path / "f.parquet"
        q.write_bytes(bytes(b))
        try:
            r = read_parquet(q)
        except ResultFileError:
            continue
        same = all(np.array_equal(r[c].to_numpy(), df[c].to_numpy()) for c in df.columns)
        changed += not (same and list(r.columns) == list(df.columns)
                        and r.attrs.get("n_rows") == 50)
    assert changed == 0
    with pytest.raises(ResultFileError, match="f.parquet"):
        (tmp_path / "f.parquet").write_bytes(data[: len(data) // 2])
        read_parquet(tmp_path / "f.parquet")


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ResultFileError, match="no such file"):
        read_parquet(tmp_path / "nope.parquet")
    with pytest.raises(ResultFileError, match="no such file"):
        read_metadata(tmp_path / "nope.parquet")


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    p = tmp_path / "x.json"
    write_json({"a": 1}, p)
    with pytest.raises(RuntimeError):
        with atomic_path(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert read_json(p) == {"a": 1}
    assert sorted(f.name for f in tmp_path.iterdir()) == ["x.json"]


def test_csv_tables_carry_their_units_beside_them(tmp_path):
    import json

    import pandas as pd

    from gearwalk.io import write_csv

    t = pd.DataFrame({"x_f": [465.8], "x_f_change_pct": [-4.6], "lambda_max_wet": [0.04],
                      "source": ["this model"]})
    write_csv(t, tmp_path / "t.csv", index=False)
    units = json.loads((tmp_path / "t.units.json").read_text())
    assert units == {"x_f": "m", "x_f_change_pct": "%", "lambda_max_wet": "rad"}
    assert pd.read_csv(tmp_path / "t.csv").equals(t)  # the CSV itself is plain
