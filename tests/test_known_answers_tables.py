"""Tables 2 and 4-7 against numbers worked out by hand: every reported error, change and
improvement with its sign and size (no simulation: the criteria are made up).

Sign conventions (the tables' captions): an *error* or a *change* is ``100 (ours / theirs - 1)``
(positive: ours larger, a longer stop); an *improvement* or a *reduction* is ``100 (1 - ours /
baseline)`` (positive: a gentler gear walk, a lower objective).
"""

import math
from dataclasses import replace

import pandas as pd
import pytest

from gearwalk.analysis.optimisation import LOCKED_SIGMA, OptimisationResult, optimum_flags
from gearwalk.analysis.validation import Baseline, read_baseline, table2
from gearwalk.definitions.paper import PAPER, Reference, optimum_table, table7


def test_table2_rows_errors_and_signs_by_hand():
    # ours chosen so that each error is a round number: +2.5 %, -10 %, +5 %, 0 %
    ours = {"x_f": 488.4 * 1.025, "sigma_max": 0.83 * 0.9, "lambda_max": 0.074 * 1.05,
            "M_b_max": 25100.0, "A_lambda": 1.0}
    t = table2(ours)
    assert list(t.columns) == ["quantity", "unit", "paper_model", "paper_prototype",
                               "this_model", "error_vs_paper_model_pct"]
    assert list(t["quantity"]) == ["x_f", "sigma_max", "lambda_max", "M_b_max"]
    assert list(t["unit"]) == ["m", "-", "rad", "N*m"]
    assert list(t["paper_model"]) == [488.4, 0.83, 0.074, 25100.0]
    assert list(t["paper_prototype"]) == [483.1, 0.91, 0.077, 25100.0]
    assert t["this_model"].tolist() == pytest.approx([500.61, 0.747, 0.0777, 25100.0])
    assert t["error_vs_paper_model_pct"].tolist() == pytest.approx([2.5, -10.0, 5.0, 0.0],
                                                                   abs=1e-9)


def test_table2_of_a_reference_without_units_or_prototype():
    ref = Reference("drop test", table2={"x_f": {"model": 400.0}})
    t = table2({"x_f": 300.0}, ref)
    assert t.to_dict("records") == [{"quantity": "x_f", "unit": "", "paper_model": 400.0,
                                     "paper_prototype": None, "this_model": 300.0,
                                     "error_vs_paper_model_pct": pytest.approx(-25.0)}]


def test_the_baseline_record_round_trips(tmp_path):
    b = Baseline({"K_p": 300.0, "runway": "dry"}, {"x_f": 480.0, "status": "ok"})
    assert b.to_dict() == {"criteria": {"x_f": 480.0, "status": "ok"},
                           "parameters": {"K_p": 300.0, "runway": "dry"}}
    b.write(tmp_path / "criteria.json")
    back = read_baseline(tmp_path / "criteria.json")
    assert back.params == b.params and back.criteria == b.criteria
    assert Baseline.from_dict(b.to_dict()) == b


BASE = {"x_f": 500.0, "lambda_max": 0.08, "sigma_max": 0.5}


def test_tables_4_to_6_rows_by_hand():
    t = optimum_table("feedback", {"K_p": 600.0, "K_I": 100.0}, {"x_f": 470.0, "lambda_max": 0.06},
                      BASE)
    paper, ours = t.iloc[0], t.iloc[1]
    assert list(t["source"]) == ["the paper (Table 5)", "this model"]
    # the paper's row against the paper's own baseline (Table 2: x_f 488.4 m)
    assert paper["x_f"] == 456.9 and paper["lambda_max"] == 0.073
    assert paper["x_f_change_pct"] == pytest.approx(100 * (456.9 / 488.4 - 1))
    assert paper["x_f_change_pct"] == pytest.approx(-6.4496314, abs=1e-6)
    assert paper["lambda_improvement_pct"] == 1.35
    assert (paper["K_p"], paper["K_I"], paper["K_D"]) == (544.0, 2236.0, 6.0)
    assert isinstance(paper["K_D"], float)
    # ours against our baseline: 470/500 - 1 = -6 % (shorter), 1 - 0.06/0.08 = +25 %
    assert ours["x_f_change_pct"] == pytest.approx(-6.0)
    assert ours["lambda_improvement_pct"] == pytest.approx(25.0)
    assert (ours["x_f"], ours["lambda_max"], ours["K_p"], ours["K_I"]) == (470.0, 0.06, 600.0,
                                                                           100.0)
    assert math.isnan(ours["K_D"])  # not one of this case's variables
    # a worse design: a longer stop is a positive change, a harsher gear walk a negative gain
    t = optimum_table("feedback", {}, {"x_f": 520.0, "lambda_max": 0.1}, BASE)
    assert t.iloc[1]["x_f_change_pct"] == pytest.approx(4.0)
    assert t.iloc[1]["lambda_improvement_pct"] == pytest.approx(-25.0)


def test_tables_4_to_6_of_a_case_or_reference_without_a_published_row():
    t = optimum_table("own_case", {"K_p": 1.0}, {"x_f": 450.0, "lambda_max": 0.072}, BASE)
    assert list(t["source"]) == ["this model"] and t.iloc[0]["x_f_change_pct"] == \
        pytest.approx(-10.0) and t.iloc[0]["lambda_improvement_pct"] == pytest.approx(10.0)
    ref = Reference("rig", table2={"x_f": {"model": 400.0}},
                    optima={"c": {"x_f": 380.0, "lambda_max": 0.05, "improvement": 7.0,
                                  "variables": {"K_p": 5}}})
    t = optimum_table("c", {}, {"x_f": 450.0, "lambda_max": 0.072}, BASE, ref)
    assert t.iloc[0]["source"] == "rig (Table -)"
    assert t.iloc[0]["x_f_change_pct"] == pytest.approx(-5.0)  # against the rig's 400 m
    assert t.iloc[0]["lambda_improvement_pct"] == 7.0


def test_table7_rows_order_and_changes_by_hand():
    front = pd.DataFrame({"K_p": [1.0, 2.0], "K_I": [3.0, 4.0], "K_D": [5.0, 6.0],
                          "b": [7.0, 8.0], "lambda_max": [0.06, 0.07], "x_f": [510.0, 490.0]})
    t = table7(front, BASE)
    assert list(t["source"]) == ["paper"] * 9 + ["this model"] * 2
    first = t.iloc[0]
    assert (first["K_p"], first["K_I"], first["K_D"], first["b"]) == (529, 2078, 6, 675)
    assert first["lambda_improvement_pct"] == pytest.approx(100 * (1 - 0.0732 / 0.074))
    assert first["lambda_improvement_pct"] == pytest.approx(1.0810811, abs=1e-6)
    assert first["x_f_change_pct"] == pytest.approx(100 * (456.1 / 488.4 - 1))
    assert t.iloc[8]["x_f_change_pct"] == pytest.approx(100 * (506.3 / 488.4 - 1))
    ours = t.iloc[9:]
    # ours sorted by decreasing lambda_max: the 0.07 row (K_p 2) first
    assert list(ours["K_p"]) == [2.0, 1.0] and list(ours["b"]) == [8.0, 7.0]
    assert list(ours["K_I"]) == [4.0, 3.0] and list(ours["K_D"]) == [6.0, 5.0]
    assert ours["lambda_improvement_pct"].tolist() == pytest.approx([12.5, 25.0])
    assert ours["x_f_change_pct"].tolist() == pytest.approx([-2.0, 2.0])
    assert list(ours["lambda_max"]) == [0.07, 0.06] and list(ours["x_f"]) == [490.0, 510.0]
    own = replace(PAPER, name="rig", table7=[(1, 2, 3, 4, 0.037, 244.2)])
    t = table7(front.iloc[:0], BASE, own)
    assert t.to_dict("records") == [{"source": "rig", "K_p": 1, "K_I": 2, "K_D": 3, "b": 4,
                                     "lambda_max": 0.037,
                                     "lambda_improvement_pct": pytest.approx(50.0),
                                     "x_f": 244.2, "x_f_change_pct": pytest.approx(-50.0)}]


def test_optimum_flags_bounds_tolerance_and_lock_by_hand():
    bounds = {"K_p": [10.0, 2010.0], "k_lambda": [1571400.0, 1920600.0], "K_D": [0.0, 30.0]}
    # the tolerance is 1e-3 of the width: 2 for K_p, 349.2 for k_lambda, 0.03 for K_D
    assert optimum_flags({"K_p": 12.0, "K_D": 15.0}, bounds, {}) == [
        "K_p on its lower bound (10)"]
    assert optimum_flags({"K_p": 12.01}, bounds, {}) == []
    assert optimum_flags({"K_p": 2008.0}, bounds, {}) == ["K_p on its upper bound (2010)"]
    assert optimum_flags({"K_p": 2007.99}, bounds, {}) == []
    assert optimum_flags({"k_lambda": 1920600.0 - 349.0}, bounds, {}) == [
        "k_lambda on its upper bound (1920600)"]  # 1e4 and more: no exponent
    assert optimum_flags({"k_lambda": 1571400.0}, bounds, {}) == [
        "k_lambda on its lower bound (1571400)"]
    assert optimum_flags({"K_D": 0.03, "b": 1.0}, bounds, {}) == ["K_D on its lower bound (0)"]
    assert optimum_flags({"K_D": 0.0301}, bounds, {}) == []
    assert optimum_flags({"K_p": 500.0}, {"K_p": [0.5, 9000.5]}, {}) == []
    assert optimum_flags({"K_p": 0.5}, {"K_p": [0.5, 9000.5]}, {}) == [
        "K_p on its lower bound (0.5)"]
    # a locked wheel from sigma_max 0.99 on
    assert LOCKED_SIGMA == 0.99
    assert optimum_flags({}, {}, {"sigma_max": 0.99}) == ["wheel locked: sigma_max 0.990"]
    assert optimum_flags({}, {}, {"sigma_max": 0.9899}) == []
    assert optimum_flags({}, {}, {}) == []
    assert optimum_flags({"K_p": 10.0}, bounds, {"sigma_max": 1.0}, rel=0.0) == [
        "K_p on its lower bound (10)", "wheel locked: sigma_max 1.000"]


def test_an_optimums_improvement_is_of_its_own_objective():
    o = OptimisationResult({"K_p": 10.0}, {"lambda_max": 0.06, "A_lambda": 0.03, "x_f": 450.0},
                           True, {"lambda_max0": 0.08, "A_lambda0": 0.04, "x_f0": 500.0},
                           objective="A_lambda", bounds={"K_p": [10.0, 20.0]})
    assert o.improvement == pytest.approx(25.0)
    d = o.to_dict()
    assert d["improvement_pct"] == pytest.approx(25.0)
    assert d["lambda_improvement_pct"] == pytest.approx(25.0)
    o.criteria["lambda_max"] = 0.1
    assert o.to_dict()["lambda_improvement_pct"] == pytest.approx(-25.0)
    assert o.improvement == pytest.approx(25.0)
    assert o.flags == ["K_p on its lower bound (10)"]


# workflow/scripts/optima.py run as Snakemake would, on a stand-in simulator whose criteria
# follow from the design by a rule simple enough to work out every cell of Tables 4-6

RUNWAY_X = {"dry": 0.0, "wet": 100.0, "icy": 300.0}
RUNWAY_L = {"dry": 1.0, "wet": 0.9, "icy": 0.5}


def _criteria_of(run):
    rw = run.get("runway", "dry")
    return {"x_f": 450.0 + 10.0 * run.get("K_D", 0.0) + RUNWAY_X[rw],
            "lambda_max": (0.09 - 1e-5 * run.get("K_p", 0.0)) * RUNWAY_L[rw],
            "sigma_max": 0.4, "A_lambda": 0.02, "status": "ok"}


class _Named(dict):
    __getattr__ = dict.__getitem__


def _run_optima_script(tmp_path, monkeypatch):
    import logging
    import runpy
    import sys
    from pathlib import Path

    import gearwalk
    import gearwalk.presentation.plotting
    from gearwalk.io import set_job, write_json

    class Result:
        def to_frame(self):
            return pd.DataFrame({"t": [0.0, 1.0], "lambda": [0.0, 0.01]})

    monkeypatch.setattr(gearwalk, "simulate", lambda *a, **k: Result())
    monkeypatch.setattr(gearwalk, "simulate_batch",
                        lambda runs, **k: pd.DataFrame([_criteria_of(r) for r in runs]))
    monkeypatch.setattr(gearwalk.presentation.plotting, "fig8", lambda series, path: None)
    monkeypatch.setattr(sys, "excepthook", sys.excepthook)
    Baseline({}, {"x_f": 500.0, "lambda_max": 0.08, "sigma_max": 0.5, "A_lambda": 0.02}
             ).write(tmp_path / "criteria.json")
    ours = OptimisationResult({"K_p": 600.0, "K_I": 1000.0, "K_D": 5.0},
                              {"x_f": 490.0, "lambda_max": 0.07, "sigma_max": 0.6},
                              True, {"lambda_max0": 0.08}, case="feedback",
                              bounds={"K_p": [10, 2000], "K_I": [0, 3000], "K_D": [5, 30]})
    ours.write(tmp_path / "feedback.json")
    soft = OptimisationResult({"K_p": 1000.0}, {"x_f": 505.0, "lambda_max": 0.085,
                                                "sigma_max": 0.3, "A_lambda": 0.015},
                              False, {"A_lambda0": 0.02, "lambda_max0": 0.08}, case="soft", objective="A_lambda",
                              bounds={"K_p": [10, 2000]})
    soft.write(tmp_path / "soft.json")
    write_json({"variants": {"ps": {"variables": {"K_p": 100.0, "K_I": 0.0, "K_D": 10.0},
                                    "criteria": {"x_f": 480.0, "lambda_max": 0.09,
                                                 "sigma_max": 0.995},
                                    "feasible": False}}}, tmp_path / "feedback_paper.json")
    write_json({"variants": {}}, tmp_path / "soft_paper.json")
    out = _Named(series=str(tmp_path / "series.parquet"), tables=str(tmp_path / "t.csv"),
                 figure=str(tmp_path / "fig8.png"))
    sm = _Named(input=_Named(baseline=str(tmp_path / "criteria.json"), reference=[],
                             optima=[str(tmp_path / "feedback.json"), str(tmp_path / "soft.json")],
                             paper=[str(tmp_path / "feedback_paper.json"),
                                    str(tmp_path / "soft_paper.json")]),
                output=out, params=_Named(model={}, cases=["feedback", "soft"]),
                log=[str(tmp_path / "optima.log")], rule="optima", wildcards=_Named())
    script = Path(__file__).resolve().parents[1] / "workflow" / "scripts" / "optima.py"
    try:
        runpy.run_path(str(script), init_globals={"snakemake": sm})
    finally:
        set_job(None)
        log = logging.getLogger("gearwalk")
        log.handlers.clear()
        log.propagate = True
    return pd.read_csv(out.tables)


def test_tables_4_to_6_as_the_workflow_writes_them(tmp_path, monkeypatch):
    t = _run_optima_script(tmp_path, monkeypatch)
    fb = t[t["case"] == "feedback"].set_index("source")
    assert list(fb.index) == ["the paper (Table 5)", "this model: our optimiser",
                              "this model: the paper's design",
                              "this model: the paper's optimiser (ps)"]
    # the paper's row as published, not judged, not run on the runways
    p = fb.loc["the paper (Table 5)"]
    assert p["x_f_change_pct"] == pytest.approx(-6.4496314, abs=1e-5)
    assert p["lambda_improvement_pct"] == 1.35
    assert pd.isna(p["objective"]) and pd.isna(p["x_f_wet"]) and pd.isna(p["feasible"])
    # our optimiser: x_f 490 against 500 (-2 %), lambda_max 0.07 against 0.08 (+12.5 %)
    o = fb.loc["this model: our optimiser"]
    assert (o["x_f"], o["lambda_max"], o["K_p"], o["K_I"], o["K_D"]) == (490.0, 0.07, 600.0,
                                                                         1000.0, 5.0)
    assert o["x_f_change_pct"] == pytest.approx(-2.0)
    assert o["lambda_improvement_pct"] == pytest.approx(12.5)
    assert o["objective"] == "lambda_max" and o["objective_reduction_pct"] == pytest.approx(12.5)
    assert o["sigma_max"] == 0.6 and o["flags"] == "K_D on its lower bound (5)"
    assert bool(o["feasible"]) is True
    # the stand-in on the wet (+100 m, 0.9 lambda) and icy (+300 m, 0.5 lambda) runways
    assert (o["x_f_wet"], o["x_f_icy"]) == (600.0, 800.0)
    assert o["lambda_max_wet"] == pytest.approx(0.0756) and o["lambda_max_icy"] == \
        pytest.approx(0.042)
    # the paper's design (K_p 544, K_I 2236, K_D 6) run on the stand-in: 510 m, 0.08456 rad
    d = fb.loc["this model: the paper's design"]
    assert (d["K_p"], d["K_I"], d["K_D"]) == (544.0, 2236.0, 6.0)
    assert d["x_f"] == pytest.approx(510.0) and d["x_f_change_pct"] == pytest.approx(2.0)
    assert d["lambda_max"] == pytest.approx(0.08456)
    assert d["lambda_improvement_pct"] == pytest.approx(-5.7)
    assert d["objective_reduction_pct"] == pytest.approx(-5.7) and d["sigma_max"] == 0.4
    assert pd.isna(d["flags"]) and pd.isna(d["feasible"])
    assert (d["x_f_wet"], d["x_f_icy"]) == (610.0, 810.0)
    assert d["lambda_max_wet"] == pytest.approx(0.076104)
    # the paper's optimiser's variant: as it recorded itself
    v = fb.loc["this model: the paper's optimiser (ps)"]
    assert v["x_f_change_pct"] == pytest.approx(-4.0)
    assert v["lambda_improvement_pct"] == pytest.approx(-12.5)
    assert v["objective_reduction_pct"] == pytest.approx(-12.5)
    assert v["flags"] == "K_I on its lower bound (0); wheel locked: sigma_max 0.995"
    assert bool(v["feasible"]) is False and v["sigma_max"] == 0.995
    assert (v["x_f_wet"], v["x_f_icy"]) == (650.0, 850.0)
    assert v["lambda_max_icy"] == pytest.approx(0.0445)
    # a case of our own, judged by its own objective A_lambda (0.015 against 0.02: 25 %)
    s = t[t["case"] == "soft"]
    assert list(s["source"]) == ["this model: our optimiser"]
    s = s.iloc[0]
    assert s["objective"] == "A_lambda" and s["objective_reduction_pct"] == pytest.approx(25.0)
    assert s["lambda_improvement_pct"] == pytest.approx(-6.25)
    assert s["x_f_change_pct"] == pytest.approx(1.0) and bool(s["feasible"]) is False
    assert pd.isna(s["flags"]) and s["x_f_wet"] == 550.0 and s["lambda_max_wet"] == \
        pytest.approx(0.072)


def test_optimum_flags_write_large_bounds_without_decimals():
    from gearwalk.analysis.optimisation import optimum_flags

    # 10 000.7 and more: no decimals (10001); below: as %g
    assert optimum_flags({"K_I": 10000.7}, {"K_I": [0.0, 10000.7]}, {}) == [
        "K_I on its upper bound (10001)"]
    assert optimum_flags({"K_I": 9999.5}, {"K_I": [0.0, 9999.5]}, {}) == [
        "K_I on its upper bound (9999.5)"]
