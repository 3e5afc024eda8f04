"""Integrator and controller: physics checks, convergence, statuses, batches."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import gearwalk as gw
from gearwalk.app.config import study_model
from gearwalk.definitions.parameters import pack
from gearwalk.kernel import model
from gearwalk.sets import resolve


def test_static_equilibrium_without_braking():
    # no braking before t_brake = 6 s: lambda, s and delta_t settle where springs meet weight
    r = gw.simulate({"t_brake": 6.0, "t_max": 6.5})
    df = r.to_frame()
    p = r.params
    M_t = p["M"] + p["m1"] + p["m2"] + p["m_w"]
    m_s = p["m2"] + p["m_w"]
    end = df[(df.t > 5.0) & (df.t < 5.9)]
    assert np.allclose(end["delta_t"], M_t * p["g"] / p["k_t"], rtol=2e-3)
    assert np.allclose(end["s"], (M_t - m_s) * p["g"] / p["k_s"], rtol=2e-3)
    assert np.all(np.abs(end["lambda"]) < 2e-4)
    assert np.all(np.abs(end["sigma"]) < 1e-3)  # free rolling


def test_energy_is_conserved_without_friction_and_damping():
    over = {"runway": "frictionless", "c_s": 0.0, "c_lambda": 0.0, "c_tx": 0.0,
            "t_brake": 3.0, "t_max": 3.5}
    r = gw.simulate(over)
    df = r.to_frame()
    p = pack(r.params)
    e = []
    for row in df[df.t < 2.99].itertuples():
        y = np.zeros(12)
        y[0], y[1], y[2], y[4] = row.x_f, row.z_f, row.__getattribute__("_6"), row.s
        y[6], y[7], y[8], y[10] = row.v_f, row.v_z, row.dlambda, row.ds
        y[9], y[11] = row.omega_w, row.omega_t
        e.append(model.energy(y, p))
    e = np.array(e)
    kinetic = 0.5 * 7301.9 * 77.0**2
    assert np.ptp(e) / kinetic < 1e-7
    # and damping does dissipate
    r2 = gw.simulate({**over, "c_s": 2.9e4})
    assert r2.to_frame()["z_f"].iloc[2000:2900].std() < df["z_f"].iloc[2000:2900].std()


CASES = [(rw, v) for rw in ("dry", "wet", "icy") for v in (0.5, 1.0, 2.0)]
MODEL = study_model(yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "config.yaml")
                       .read_text())["model"])  # the study's (identified) model


@pytest.mark.parametrize("runway,sink", CASES)
@pytest.mark.parametrize("integrator", ["etd4", "rk4"])
def test_step_halving_changes_xf_and_lambda_max_little(runway, sink, integrator):
    base = {**MODEL, "runway": runway, "sink_speed": sink, "integrator": integrator}
    a = gw.criteria(gw.simulate(base))
    b = gw.criteria(gw.simulate({**base, "dt": 5.0e-4, "slip_step_factor": 1.25,
                                 "etd_step_factor": 10.0}))
    assert a["status"] == "ok" and b["status"] == "ok"
    for k in ("x_f", "lambda_max"):
        d = abs(a[k] / b[k] - 1)
        if runway == "dry" and k == "x_f":
            assert d < 5e-3, k
        # The sampled anti-skid loop's lock/release decisions make some criteria sensitive:
        # lambda_max at brake onset on the dry runway (the wheel locks after the wound-up
        # integrator) and x_f on wet and icy runways move by up to ~1 % when v_0 changes by
        # micrometres per second at a fixed step. The step's effect must stay within that
        # intrinsic spread (README, "Accuracy and speed").
        vals = [a[k]] + [gw.criteria(gw.simulate({**base, "v_0": 77.0 + dv}))[k]
                         for dv in (1e-6, 2e-6, 1e-5, 1e-4)]
        spread = (max(vals) - min(vals)) / a[k]
        assert d < max(5e-3, 2.0 * spread), k
        assert d < 3e-2, k


@pytest.mark.parametrize("runway", ["dry", "wet"])
def test_sensitivity_to_the_touchdown_speed_stays_within_the_documented_spread(runway):
    # the sampled loop's lock/release decisions make the criteria sensitive to micrometre-
    # per-second changes of v_0 (README, "Accuracy and speed"): x_f to ~0.15 %, lambda_max
    # (decided at brake onset) to ~0.7 % on the study model
    cs = [gw.criteria(gw.simulate({**MODEL, "runway": runway, "v_0": 77.0 + d}))
          for d in (0.0, 2e-6, 1e-5)]
    for k, bound in (("x_f", 5e-3), ("lambda_max", 1.5e-2)):
        v = [c[k] for c in cs]
        assert (max(v) - min(v)) / v[0] < bound, k


@pytest.mark.parametrize("runway,sink", CASES)
def test_runs_stop_ok_and_respect_model_limits(runway, sink):
    # the study's model (its torque lag after Eq. 12: 0 <= M_b <= M_sm), then the package's
    # base model, whose M_b is Eq. 12's own (the play between the rising and falling lines)
    r = gw.simulate({"runway": runway, "sink_speed": sink})
    assert r.status == "ok" and r.params["lag"] == "torque"
    df = r.to_frame()
    assert df["v_f"].iloc[-1] < 1.0 and (df["omega_t"] >= 0).all()
    assert ((df["M_b"] >= 0) & (df["M_b"] <= r.params["M_sm"] + 1e-9)).all()
    r = gw.simulate({"runway": runway, "sink_speed": sink}, model=None)
    assert r.status == "ok"
    df = r.to_frame()
    assert df["v_f"].iloc[-1] < 1.0
    assert (df["omega_t"] >= 0).all()  # a locked wheel never turns backwards
    p = r.params
    dp = np.maximum(df["P_b"] - p["P_0"], 0)
    k1 = p["M_sm"] / (p["P_m"] - p["P_0"])
    k2 = p["M_sm"] / (p["P_x"] - p["P_0"])
    # Eqs. 12-14: the torque stays between the rising and falling lines, capped at M_sm
    assert (df["M_b"] >= np.minimum(k1 * dp, p["M_sm"]) - 1e-6).all()
    assert (df["M_b"] <= k2 * dp + 1e-6).all()
    assert (df["M_b"] <= p["M_sm"] + 1e-9).all()
    assert ((df["P_cmd"] >= 0) & (df["P_cmd"] <= p["P_m"])).all()
    assert (df.loc[df.t < p["t_brake"] - 1e-9, "P_b"] == 0).all()


def test_icy_runway_is_longer_than_dry():
    xs = [gw.criteria(gw.simulate({"runway": rw}))["x_f"] for rw in ("dry", "wet", "icy")]
    assert xs[0] < xs[1] < xs[2]


def test_no_derivative_kick_at_brake_onset():
    r = gw.simulate({"K_D": 30.0, "tau_valve": 0.0})
    df = r.to_frame()
    p = r.params
    k = r.brake_index
    e = df["sigma_ref"].iloc[k] - df["sigma"].iloc[k]
    expect = min(max(p["K_p"] * e + p["K_I"] * e * p["dt_ctrl"], 0.0), p["P_m"])
    assert df["P_cmd"].iloc[k] == pytest.approx(expect)


def test_feedforward_target_follows_eq20():
    # on the study's model, whose target pole is b_scale b (identified)
    r = gw.simulate({"b": 10.0})
    df = r.to_frame()
    p = r.params
    t = df["t"].to_numpy()
    on = t >= p["t_brake"]
    pole = 10.0 * p["b_scale"]
    expect = p["sigma_m"] * (1 - np.exp(-pole * (t[on] - p["t_brake"])))
    assert np.allclose(df["sigma_ref"].to_numpy()[on], expect)
    assert gw.criteria(r)["lambda_max"] < gw.criteria(gw.simulate())["lambda_max"]


def test_t_max_is_marked_not_cut_silently():
    r = gw.simulate({"t_max": 3.0})
    df = r.to_frame()
    c = gw.criteria(r)
    assert r.status == "t_max" and c["status"] == "t_max"
    # the series run to t_max, the aircraft still rolling (about 62 of 77 m/s), and x_f is the
    # distance covered by then, not a stopping distance
    assert df["t"].iloc[-1] == pytest.approx(3.0)
    assert 55.0 < df["v_f"].iloc[-1] < 70.0
    assert c["x_f"] == df["x_f"].iloc[-1] < 0.5 * gw.criteria(gw.simulate())["x_f"]


def test_divergence_is_a_status_not_a_crash():
    # a strut far too soft for the braking load folds the gear: lambda > 1 rad (with a shock
    # absorber damped ten times the study's, so that its stroke stays within its travel: a
    # stroke beyond full extension would end the run first, as 'overextended')
    fold = {"k_lambda": 1.0, "c_lambda": 0.0, "c_s": 2.9e5}
    r = gw.simulate(fold)
    assert r.status == "diverged" and abs(r.to_frame()["lambda"].iloc[-1]) > 1.0
    df = gw.simulate_batch([fold, {}, {"k_lambda": 1.0, "c_lambda": 0.0}])
    assert list(df["status"]) == ["diverged", "ok", "overextended"]


def test_batch_equals_single_runs_and_is_deterministic():
    sets = [{}, {"K_p": 500.0}, {"b": 64.0, "K_p": 1056.0, "K_I": 2117.0, "K_D": 6.0},
            {"runway": "wet", "sink_speed": 2.0}]
    batch = gw.simulate_batch(sets)
    again = gw.simulate_batch(sets, threads=1, memo=False)  # simulated again, on one thread
    for i, s in enumerate(sets):
        single = gw.criteria(gw.simulate(s))
        for k in ("x_f", "lambda_max", "A_lambda", "A_Mb_hf", "sigma_max"):
            assert batch[k].iloc[i] == single[k]
            assert again[k].iloc[i] == single[k]


def test_memo_serves_repeated_sets_with_the_simulated_criteria(tmp_path, monkeypatch):
    # a set asked for twice in a batch, or again in a later batch, is simulated once: the
    # memo's rows equal a fresh simulation's, and only the simulated runs count as run
    from gearwalk import simulation

    monkeypatch.setattr(simulation, "_MEMO", {})
    monkeypatch.setenv("GEARWALK_RUN_LOG", str(tmp_path))
    a, b = {"K_p": 640.0}, {"K_p": 910.0, "K_I": 20.0}
    first = gw.simulate_batch([a, b, a], with_inputs=False)
    second = gw.simulate_batch([b, {"K_p": 300.0}], with_inputs=False)
    fresh = gw.simulate_batch([a, b, a, b, {"K_p": 300.0}], with_inputs=False, memo=False)
    both = pd.concat([first, second], ignore_index=True)
    assert both.drop(columns="run_time").equals(fresh.drop(columns="run_time"))
    assert list(both["run_time"] > 0) == [True, True, False, False, True]
    assert first.loc[0, "x_f"] != first.loc[1, "x_f"]  # the sets differ, so do their rows
    lines = [ln.split("\t") for ln in next(tmp_path.glob("*.tsv")).read_text().splitlines()]
    assert [(int(ln[0]), int(ln[4])) for ln in lines] == [(2, 3), (1, 2), (5, 5)]
    # other criteria settings are another key
    other = gw.simulate_batch([a], with_inputs=False, settings={"window": 256, "overlap": 128})
    assert other.loc[0, "run_time"] > 0


def test_legend_cover_counts_the_points_under_a_legend():
    import matplotlib.pyplot as plt

    from gearwalk.runplots import legend_cover

    x = np.linspace(0.0, 1.0, 2001)
    fig, ax = plt.subplots()
    for level in np.linspace(0.05, 0.95, 19):  # the axes filled with lines
        ax.plot(x, np.full_like(x, level), color="0.5")
    ax.plot(x, x, label="diagonal")
    ax.legend(loc="center", fontsize=30)  # a large legend in the middle hides data
    hidden = legend_cover(fig)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))  # beside the axes: hides none
    beside = legend_cover(fig)
    plt.close(fig)
    assert 0.02 < hidden < 0.5 and beside == 0.0


def test_consistent_kinetic_energy_option_changes_the_dynamics():
    # the consistent kinetic energy (docs/model.md) keeps the braking the same (same torque peak,
    # x_f within 0.5 %) but lowers the gear walk: lambda_max -11.1 %, A_lambda -26 % (measured)
    a = gw.criteria(gw.simulate())
    b = gw.criteria(gw.simulate({"kinetic_energy": "consistent"}))
    assert b["lambda_max"] / a["lambda_max"] - 1 == pytest.approx(-0.111, abs=0.01)
    assert b["A_lambda"] / a["A_lambda"] - 1 == pytest.approx(-0.263, abs=0.03)
    assert b["x_f"] == pytest.approx(a["x_f"], rel=5e-3)
    assert b["M_b_max"] == pytest.approx(a["M_b_max"], rel=1e-9)


def test_result_frame_has_the_documented_columns():
    df = gw.simulate({"t_max": 2.0}).to_frame()
    units = {"t": "s", "x_f": "m", "v_f": "m/s", "z_f": "m", "v_z": "m/s", "lambda": "rad",
             "dlambda": "rad/s", "s": "m", "ds": "m/s", "sigma": "-", "sigma_ref": "-",
             "P_cmd": "MPa", "P_b": "MPa", "M_b": "N*m", "v_w": "m/s", "omega_t": "rad/s",
             "omega_w": "rad/s", "F_z": "N", "f_x": "N", "delta_t": "m"}
    assert list(df.columns) == list(units) and df.attrs["units"] == units
    assert np.allclose(np.diff(df["t"]), 1.0e-3) and df["t"].iloc[0] == 0.0
    # the columns are what they say: x_f integrates v_f; the slip is 1 - v_w / v_f
    x = df["x_f"].to_numpy()
    v = df["v_f"].to_numpy()
    assert np.allclose(np.diff(x), 0.5e-3 * (v[1:] + v[:-1]), rtol=1e-4)
    assert x[0] == 0.0 and v[0] == pytest.approx(77.0)


@pytest.mark.parametrize("bad,needle", [
    ({"K_q": 1.0}, "unknown parameter 'K_q'"),
    ({"K_p": "abc"}, "'K_p': value 'abc' is not a number"),
    ({"M": -1.0}, "'M': value -1.0 is out of range"),
    ({"k_t": 0.0}, "'k_t'"),
    ({"runway": "snow"}, "'runway': value 'snow' is not allowed; allowed: one of 'dry'"),
    ({"P_m": 8.0}, "P_0 < P_x < P_m"),
    ({"sigma_m": 1.5}, "'sigma_m'"),
])
def test_bad_parameters_raise_clear_errors(bad, needle):
    with pytest.raises(gw.ParameterError) as exc:
        resolve(bad)
    assert needle in str(exc.value)
    with pytest.raises(gw.ParameterError):
        gw.simulate_batch([bad])


def test_fresh_compile_and_cached_code_give_identical_results(tmp_path):
    # numba's cache must not change results (fastmath did: 1e-15 differences that the chaotic
    # skid cycles amplify); two processes, the first compiles, the second loads the cache
    import os
    import subprocess
    import sys

    code = ("import gearwalk as gw; c = gw.criteria(gw.simulate()); "
            "d = gw.simulate_batch([{}, {'K_p': 700.0}]); "
            "print(repr(c['x_f']), repr(c['A_lambda']), repr(float(d['x_f'][1])))")
    env = {**os.environ, "GEARWALK_CACHE_DIR": str(tmp_path)}
    out = [subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True).stdout for _ in range(2)]
    assert out[0] == out[1]
    here = gw.criteria(gw.simulate())
    assert repr(here["x_f"]) == out[0].split()[0]


def test_published_designs_match_a_fine_reference():
    # the 13 published designs on the study model against the classical RK4 at a quarter of
    # the step: the exponential integrator (default) stays within the bench's 0.2 % on
    # lambda_max and x_f (README, "Accuracy and speed")
    from gearwalk.identification import published_designs

    designs = [d["overrides"] for d in published_designs()]
    ref = gw.simulate_batch(designs, base={**MODEL, "integrator": "rk4", "dt": 2.5e-4,
                                           "slip_step_factor": 0.625})
    got = gw.simulate_batch(designs, base=MODEL)
    assert (got["status"] == "ok").all()
    for k, tol in (("lambda_max", 2e-3), ("x_f", 2e-3)):
        assert np.max(np.abs(got[k] / ref[k] - 1)) < tol, k


def test_fine_band_rule_takes_fewer_steps_at_the_same_accuracy():
    # etd4's fine band (the smaller step limit etd_fine_factor only where the slip is near or
    # past the friction peak, below etd_fine_speed) against the same limit in every period
    # below etd_fine_speed and the classical RK4: fewer steps (measured 13207 / 13809 /
    # 17827), and x_f and lambda_max of the study's baseline within 0.2 % of both
    runs = {name: gw.simulate({**MODEL, **extra}) for name, extra in (
        ("default", {}), ("band", {"etd_fine_slope": 10.0}), ("rk4", {"integrator": "rk4"}))}
    assert runs["default"].steps < runs["band"].steps < 0.8 * runs["rk4"].steps
    crit = {k: gw.criteria(r) for k, r in runs.items()}
    for other in ("band", "rk4"):
        for k in ("x_f", "lambda_max"):
            assert abs(crit["default"][k] / crit[other][k] - 1) < 2e-3, (other, k)
    # a band that covers no speed is etd4's coarse step everywhere: fewer steps still
    coarse = gw.simulate({**MODEL, "etd_fine_speed": 0.0})
    assert coarse.steps < runs["default"].steps


def test_unowned_view_shares_memory_and_needs_a_contiguous_array():
    from gearwalk.kernel.loop import _unowned

    a = np.arange(6.0)
    v = _unowned(a)
    v[2] = -1.0
    assert a[2] == -1.0 and v.shape == a.shape
    with pytest.raises(ValueError, match="C-contiguous"):
        _unowned(a[::2])


def test_user_api_repr_plot_and_batch_inputs(tmp_path):
    r = gw.simulate()
    text = repr(r)
    assert text.startswith("SimulationResult(ok:") and len(text) < 200
    assert f"x_f {gw.criteria(r)['x_f']:.1f} m" in text
    b = gw.simulate({"K_p": 500.0})
    fig = gw.plot([r, b], path=tmp_path / "runs.png")
    assert (tmp_path / "runs.png").stat().st_size > 20000 and (tmp_path / "runs.svg").exists()
    assert "K_p=500" in fig.axes[0].get_legend().get_texts()[1].get_text()
    df = gw.simulate_batch([{"K_p": 800.0}, {"K_p": 200.0, "K_D": 3.0}])
    assert list(df.columns[:2]) == ["K_p", "K_D"] and df["K_p"].tolist() == [800.0, 200.0]
    assert np.isnan(df["K_D"].iloc[0]) or df["K_D"].iloc[0] is None
    single = gw.criteria(gw.simulate({"K_p": 200.0, "K_D": 3.0}))
    assert df["x_f"].iloc[1] == single["x_f"]  # the row is the run it names
    plain = gw.simulate_batch([{"K_p": 800.0}], with_inputs=False)
    assert plain.columns[0] == "x_f"


def test_a_second_checkout_is_cold_although_the_cache_folder_exists(tmp_path):
    """Numba files machine code per source folder: a cache folder filled by one checkout
    holds nothing for another, which compiles again, so the notice must show there too
    (issue 37: a silent 52 s first run)."""
    from numba.core.caching import _CacheLocator

    from gearwalk.core import cache

    loop = Path(cache.__file__).resolve().parents[1] / "kernel" / "loop.py"
    assert cache.is_cold(tmp_path)  # empty
    other = tmp_path / _CacheLocator.get_suitable_cache_subpath("/elsewhere/gearwalk/kernel/loop.py")
    other.mkdir(parents=True)
    (other / "loop.run_packed-203.py311.nbi").write_bytes(b"")
    assert cache.is_cold(tmp_path)  # another checkout's machine code only
    mine = tmp_path / _CacheLocator.get_suitable_cache_subpath(str(loop))
    mine.mkdir(parents=True)
    (mine / "control.pid_setup-121.py311.nbi").write_bytes(b"")
    assert cache.is_cold(tmp_path)  # this checkout's, but not the time loop's
    (mine / "loop.run_packed-203.py311.nbi").write_bytes(b"")
    assert not cache.is_cold(tmp_path)


def test_compare_two_runs_by_hand_and_plot_on_an_axes(tmp_path):
    """gw.compare: the criteria side by side, the change of the second against the first as
    100 (b / a - 1), from runs, criteria dicts or saved files; .plot draws on a given axes."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    a, b = gw.simulate(), gw.simulate({"K_p": 500.0})
    ca, cb = gw.criteria(a), gw.criteria(b)
    c = gw.compare(a, b, labels=("base", "K_p 500"))
    t = c.to_frame()
    assert list(t.columns) == ["base", "K_p 500", "unit", "change_pct"]
    for k in ("x_f", "lambda_max", "A_lambda"):
        assert t.loc[k, "base"] == ca[k] and t.loc[k, "K_p 500"] == cb[k]
        assert t.loc[k, "change_pct"] == pytest.approx(100.0 * (cb[k] / ca[k] - 1.0), rel=1e-12)
    assert t.loc["x_f", "unit"] == "m" and t.loc["lambda_max", "unit"] == "rad"
    assert t.loc["status", "base"] == "ok"
    assert gw.compare({"x_f": 400.0}, {"x_f": 420.0}).table.loc["x_f", "change_pct"] == \
        pytest.approx(5.0)
    fig, ax = plt.subplots()
    assert c.plot(ax=ax) is fig and len(ax.patches) == t["change_pct"].notna().sum()
    # gw.plot into a caller's axes: one quantity on one Axes, Fig. 4's panels on four
    fig, ax = plt.subplots()
    assert gw.plot([a, b], labels=["a", "b"], ax=ax, quantity="M_b") is fig
    assert len(ax.lines) == 2 and "brake torque" in ax.get_ylabel()
    assert np.array_equal(ax.lines[1].get_ydata(), b.to_frame()["M_b"].to_numpy())
    fig, axes = plt.subplots(2, 2)
    assert gw.plot([a, b], ax=axes) is fig and len(axes[1, 0].lines) == 2
    with pytest.raises(ValueError, match="quantity: 'speed'"):
        gw.plot([a], ax=plt.subplots()[1], quantity="speed")
    with pytest.raises(ValueError, match="ax: 3 axes given"):
        gw.plot([a], ax=plt.subplots(1, 3)[1])
    plt.close("all")
