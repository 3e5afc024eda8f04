"""Model parameters: names, units, defaults, validation and packing.

Every quantity is in SI units except pressures, which are in MPa (the paper's
unit). The controller gains therefore carry MPa: ``K_p`` in MPa per unit slip,
``K_I`` in MPa/s, ``K_D`` in MPa*s.

Published defaults come from the paper's Table 1 and Table B.1. The paper does
not publish ``J1 J2 J_wl P_m M_sm sigma_m tau_valve N_d`` nor how its
controller and actuator were implemented; the *model-form options* (the
controller start, the target's time scale, integrator limits, valve dynamics,
...) make each reading of the text a parameter. The package defaults are the
model of the first study (the Table-2 calibration); the study's baseline
(``config/config.yaml`` ``model:``) is the form chosen by the ``identify``
stage. See docs/model.md, "model-form options", for the sentence of the paper
behind each option.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.cache import njit
from ..core.errors import InputError

__all__ = [
    "brake_index",
    "ParameterError",
    "PARAMETERS",
    "RUNWAYS",
    "default_parameters",
    "resolve",
    "pack",
    "units",
]


class ParameterError(InputError):
    """A parameter name or value that the model does not accept."""


# Documented limits (docs/parameters.md): the controller periods a run may take
# (t_max / dt_ctrl: 2e6 is 2000 s at 1 ms, a 320 MB record at most) and the RK4
# steps per period (dt_ctrl / dt).
MAX_PERIODS = 2_000_000
MAX_SUBSTEPS = 1000


@dataclass(frozen=True)
class Spec:
    """One parameter: default, unit, description and the allowed range."""

    default: object
    unit: str
    description: str
    kind: str = "real"  # real | choice | optional_real
    low: float | None = None  # inclusive lower bound
    low_open: bool = False  # True: the bound itself is excluded
    high: float | None = None
    choices: tuple = ()
    none_value: float = -1.0  # optional_real: what None is packed as for the kernels


def _pos(default, unit, description):
    return Spec(default, unit, description, low=0.0, low_open=True)


def _nonneg(default, unit, description):
    return Spec(default, unit, description, low=0.0)


# Friction curve of Eq. 11: mu = D * sin(C * arctan(B * sigma)).
# "frictionless" (mu = 0) exists for verification (energy balance) only.
RUNWAYS = {
    "dry": (0.8, 1.5344, 14.0326),
    "wet": (0.4, 2.0192, 8.2098),
    "icy": (0.2, 2.0875, 7.201788),
    "frictionless": (0.0, 1.0, 1.0),
}

PARAMETERS: dict[str, Spec] = {
    # geometry (Table B.1)
    "l0": _pos(0.68, "m", "strut top to outer-cylinder mass centre"),
    "l1": _pos(0.33, "m", "piston-rod top to outer-cylinder mass centre (s = 0)"),
    "l2": _pos(0.67, "m", "piston-rod length"),
    "stroke_max": Spec(None, "m", "shock-absorber travel: a stroke beyond it ends the run as "
                       "'bottomed' (unpublished); None: the piston rod's length l2",
                       kind="optional_real", low=0.0, low_open=True),
    # masses and inertias
    "M": _pos(7020.7, "kg", "equivalent fuselage mass"),
    "m1": _pos(118.4, "kg", "outer-cylinder mass"),
    "m2": _pos(58.1, "kg", "piston-rod mass"),
    "m_w": _pos(104.7, "kg", "braking-wheel mass"),
    "J1": _nonneg(18.25, "kg*m^2", "outer cylinder about its mass centre (unpublished)"),
    "J2": _nonneg(2.173, "kg*m^2", "piston rod about its mass centre (unpublished)"),
    "J_wl": _nonneg(4.22, "kg*m^2", "wheel about its mass centre, strut rotation (unpublished)"),
    "J_w": _pos(1.15, "kg*m^2", "wheel hub about the axle"),
    "J_t": _pos(3.07, "kg*m^2", "tyre about the axle"),
    # springs and dampers
    "k_s": _pos(5.1e5, "N/m", "shock-absorber stiffness"),
    "c_s": _nonneg(2.9e4, "N*s/m", "shock-absorber damping"),
    "k_t": _pos(2.5e6, "N/m", "tyre vertical stiffness"),
    "R_w": _pos(0.38, "m", "unloaded tyre radius"),
    "R_h": _pos(0.18, "m", "hub radius"),
    "k_lambda": _pos(1.746e6, "N*m/rad", "strut fore-aft (gear-walk) stiffness"),
    "c_lambda": _nonneg(1.38e4, "N*m*s/rad", "strut fore-aft damping"),
    "k_tx": _pos(1.492e6, "N/m", "tyre longitudinal stiffness (hub-tyre spring)"),
    "c_tx": _nonneg(1980.0, "N*s/m", "tyre longitudinal damping"),
    # anti-skid controller and brake (Table 1, Eqs. 10, 12-14, 20)
    "K_p": _nonneg(105.0, "MPa", "PID proportional gain on slip error"),
    "K_I": _nonneg(2000.0, "MPa/s", "PID integral gain"),
    "K_D": _nonneg(1.0, "MPa*s", "PID derivative gain"),
    "P_0": _nonneg(1.0, "MPa", "pressure dead band (return spring)"),
    "P_x": _pos(8.3, "MPa", "pressure where the falling line k2 reaches M_sm"),
    "P_m": _pos(10.5, "MPa", "maximum brake pressure (unpublished)"),
    "M_sm": _pos(25100.0, "N*m", "maximum brake torque (unpublished)"),
    "sigma_m": Spec(0.2, "-", "optimal slip, the controller target (unpublished)",
                    low=0.0, low_open=True, high=1.0),
    "b": Spec(None, "rad/s", "feedforward pole of Eq. 20; None: step target",
              kind="optional_real", low=0.0, low_open=True),
    "tau_valve": _nonneg(0.05704, "s", "servo-valve first-order lag, 0: none (unpublished)"),
    "N_d": _pos(860.3, "rad/s", "derivative filter pole (unpublished)"),
    # model-form options of the controller -> actuator -> brake chain (unpublished readings)
    "controller_start": Spec("brake", "-", "when the PID starts: 'brake' (at t_brake) or "
                             "'touchdown' (from t = 0, output gated off until t_brake)",
                             kind="choice", choices=("brake", "touchdown")),
    "target_shape": Spec("first_order", "-", "slip target with b set: 'first_order' (Eq. 20) "
                         "or 'ramp' (linear, reaching sigma_m at 4/(b_scale b))",
                         kind="choice", choices=("first_order", "ramp")),
    "b_scale": _pos(1.0, "-", "time scale of Eq. 20: the target's pole is b_scale*b"),
    "gain_scale": _pos(1.0, "-", "factor on the PID output (the gains' units are unpublished)"),
    "derivative": Spec("error", "-", "derivative on the slip 'error' or on the 'measurement'",
                       kind="choice", choices=("error", "measurement")),
    "anti_windup": Spec("none", "-", "integrator anti-windup", kind="choice",
                        choices=("none", "clamp", "back_calculation")),
    "K_aw": _nonneg(0.0, "1/s", "back-calculation gain (anti_windup: back_calculation)"),
    "I_min": Spec(None, "MPa", "lower limit of the integrator state; None: none",
                  kind="optional_real", none_value=-math.inf),
    "I_max": Spec(None, "MPa", "upper limit of the integrator state; None: none",
                  kind="optional_real", none_value=math.inf),
    "delay": _nonneg(0.0, "s", "transport delay of the pressure command (whole periods)"),
    "rate_up": Spec(None, "MPa/s", "rise-rate limit of the valve input; None: none",
                    kind="optional_real", low=0.0, low_open=True, none_value=math.inf),
    "rate_down": Spec(None, "MPa/s", "fall-rate limit of the valve input; None: none",
                      kind="optional_real", low=0.0, low_open=True, none_value=math.inf),
    "valve": Spec("first_order", "-", "servo-valve dynamics: 'first_order' (tau_valve) or "
                  "'second_order' (omega_valve, zeta_valve)", kind="choice",
                  choices=("first_order", "second_order")),
    "omega_valve": _pos(100.0, "rad/s", "natural frequency of the second-order valve"),
    "zeta_valve": _pos(0.7, "-", "damping ratio of the second-order valve"),
    "lag": Spec("pressure", "-", "where the unpublished first-order lag acts: 'pressure' "
                "(the servo valve before Eq. 12: valve, tau_valve), 'torque' (the torque's "
                "build-up after Eq. 12: tau_torque; the PID output is Eq. 12's pressure) or "
                "'both'", kind="choice", choices=("pressure", "torque", "both")),
    "tau_torque": _nonneg(0.0, "s", "first-order lag of the brake torque after Eq. 12 "
                          "(lag: torque or both), 0: none (unpublished)"),
    "brake_hysteresis": Spec("play", "-", "'play': Eqs. 12-14 as printed; 'none': the rising "
                             "line k1 alone (to see the hysteresis' effect)", kind="choice",
                             choices=("play", "none")),
    "slip_sensor": Spec("tyre", "-", "speed the controller's slip is measured from: 'tyre' "
                        "(theta_t, Eq. 10) or 'hub' (theta_w)", kind="choice",
                        choices=("tyre", "hub")),
    # operating condition
    "runway": Spec("dry", "-", "runway surface of Eq. 11", kind="choice",
                   choices=tuple(RUNWAYS)),
    "v_0": _pos(77.0, "m/s", "touchdown forward speed"),
    "sink_speed": _nonneg(0.5, "m/s", "touchdown sink speed (z down)"),
    "t_brake": _nonneg(1.0, "s", "brake onset"),
    "v_stop": _pos(1.0, "m/s", "run ends when the fuselage speed drops below this"),
    "t_max": _pos(90.0, "s", "simulated-time limit; reaching it gives status t_max"),
    # numerics
    "dt": _pos(1.0e-3, "s", "largest integration step (RK4)"),
    "dt_ctrl": _pos(1.0e-3, "s", "controller period (zero-order hold)"),
    "integrator": Spec("etd4", "-", "'etd4': RK4 with the stiff slip mode exponential "
                       "(ETDRK4); 'rk4': classical RK4 (the first study's)", kind="choice",
                       choices=("etd4", "rk4")),
    "slip_step_factor": _pos(2.5, "-", "rk4 step limit h <= factor / (tyre-spin rate bound)"),
    "etd_step_factor": _pos(20.0, "-", "etd4 step limit h <= factor / (tyre-spin rate bound)"),
    "etd_fine_speed": _nonneg(8.0, "m/s", "etd4: below this wheel speed (down to "
                              "etd_fine_low) a period whose slip is near or past the friction "
                              "peak takes the step limit etd_fine_factor"),
    "etd_fine_factor": _pos(5.0, "-", "etd4 step limit h <= factor / (tyre-spin rate bound) "
                            "in the fine band"),
    "etd_fine_low": _nonneg(0.0, "m/s", "etd4: lower end of that fine band (below it, the "
                            "etd4 step limit again)"),
    "etd_fine_slope": Spec(0.15, "-", "etd4: 'near or past the peak' means dmu/dsigma at the "
                           "period's start below this fraction of its value at zero slip "
                           "(any value above 1: every period of the band)"),
    "lock_slip": Spec(0.5, "-", "a braked period starting with the slip above this (a "
                      "skid towards lock) or the tyre stuck takes steps of at most lock_step "
                      "(both integrators; above 1: never)", low=0.0, low_open=True),
    "lock_step": _pos(2.5e-4, "s", "largest step in such a period: the hub-tyre spring's "
                      "stick-slip cycles (33 Hz) decide the slip the controller sees"),
    "kinetic_energy": Spec("paper", "-", "'paper': T of Eq. A.2 as printed; "
                           "'consistent': strut l^2 terms counted once",
                           kind="choice", choices=("paper", "consistent")),
    "g": _pos(9.81, "m/s^2", "gravitational acceleration"),
}

# Where each base value comes from (the package's base values are the first study's model;
# the named parameter sets of gearwalk.sets override some of them, each with its own source)
_SOURCE_GROUPS = {
    "Table B.1": ("l0", "l1", "l2", "M", "m1", "m2", "m_w", "J_w", "J_t", "k_s", "c_s", "k_t",
                  "R_w", "R_h"),
    "Table 1": ("k_lambda", "c_lambda", "k_tx", "c_tx", "K_p", "K_I", "K_D", "P_0", "P_x"),
    "Section 2.3 (the landing case)": ("runway", "v_0", "sink_speed", "t_brake"),
    "Eq. 20 (no feedforward filter in the baseline)": ("b",),
    "assumed (unpublished)": ("J1", "J2", "J_wl", "P_m", "M_sm", "sigma_m", "tau_valve",
                              "N_d", "stroke_max"),
    "model-form option (an unpublished reading of the paper; docs/model.md)": (
        "controller_start", "target_shape", "b_scale", "gain_scale", "derivative",
        "anti_windup", "K_aw", "I_min", "I_max", "delay", "rate_up", "rate_down", "valve",
        "omega_valve", "zeta_valve", "lag", "tau_torque", "brake_hysteresis", "slip_sensor",
        "kinetic_energy"),
    "physical constant": ("g",),
}
BASE_SOURCES = {name: src for src, names in _SOURCE_GROUPS.items() for name in names}
for _name in PARAMETERS:  # everything else is a numerical or run setting
    BASE_SOURCES.setdefault(_name, "numerical or run setting")

# Order of the numeric vector handed to the compiled kernels: every parameter
# except runway and kinetic_energy has a slot (a choice as its index in
# ``choices``, an optional value as ``none_value`` when None), then derived slots:
# runway D, C, B, kappa and the exact discretisation of the second-order valve.
_SLOTTED = [k for k in PARAMETERS if k not in ("runway", "kinetic_energy")]
INDEX = {name: i for i, name in enumerate(_SLOTTED)}
for _name in ("mu_D", "mu_C", "mu_B", "kappa", "v2_a00", "v2_a01", "v2_a10", "v2_a11",
              "v2_b0", "v2_b1"):
    INDEX[_name] = len(INDEX)
N_PARAM = len(INDEX)


def choice_code(name: str, value: str) -> float:
    """The packed code of a choice parameter's value (its index in ``choices``)."""
    return float(PARAMETERS[name].choices.index(value))


@njit
def brake_index(t_brake, dt_ctrl):
    """Index of the controller period at brake onset, ``round(t_brake / dt_ctrl)``
    (used by the kernels, the criteria and the plots alike)."""
    return int(round(t_brake / dt_ctrl))


def default_parameters() -> dict:
    """Return a fresh dict of every parameter at its default value."""
    return {k: s.default for k, s in PARAMETERS.items()}


def units() -> dict:
    """Return ``{name: unit}`` for every parameter."""
    return {k: s.unit for k, s in PARAMETERS.items()}


def allowed(spec: Spec) -> str:
    """What a parameter accepts, in words."""
    if spec.kind == "choice":
        return "one of " + ", ".join(repr(c) for c in spec.choices)
    lo = "" if spec.low is None else (f"> {spec.low:g}" if spec.low_open else f">= {spec.low:g}")
    hi = "" if spec.high is None else f"<= {spec.high:g}"
    txt = " and ".join(t for t in (lo, hi) if t) or "any finite number"
    if spec.kind == "optional_real":
        txt = f"null (none) or a number {txt}"
    else:
        txt = f"a number {txt}"
    return txt


def check_value(name: str, value, spec: Spec):
    if spec.kind == "choice":
        if value not in spec.choices:
            raise ParameterError(f"parameter {name!r}: value {value!r} is not allowed; "
                                 f"allowed: {allowed(spec)}")
        return value
    if spec.kind == "optional_real" and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"parameter {name!r}: value {value!r} is not a number; "
                             f"allowed: {allowed(spec)}")
    v = float(value)
    bad = not math.isfinite(v)
    if spec.low is not None:
        bad |= v <= spec.low if spec.low_open else v < spec.low
    if spec.high is not None:
        bad |= v > spec.high
    if bad:
        raise ParameterError(f"parameter {name!r}: value {value!r} is out of range; "
                             f"allowed: {allowed(spec)} [{spec.unit}]")
    return v


def resolve(overrides: dict | None = None, base: dict | None = None) -> dict:
    """Merge ``overrides`` into the defaults and validate every value.

    Parameters
    ----------
    overrides : dict, optional
        ``{name: value}``; names must be keys of :data:`PARAMETERS`.
    base : dict, optional
        Values applied before ``overrides`` (a named parameter set's:
        :func:`gearwalk.sets.resolve` takes a set's name); ``None``: the package's base
        values (the first study's, ``table2_calibration``).

    Returns
    -------
    dict
        The complete, validated parameter set (plain Python values).

    Raises
    ------
    ParameterError
        For an unknown name, a non-number, a value out of its range, or an
        inconsistent set (``P_m`` must exceed ``P_x``, which must exceed ``P_0``).
    """
    params = default_parameters()
    if isinstance(base, str):
        raise TypeError(f"resolve: base {base!r} is a set's name; gearwalk.sets.resolve takes "
                        "one (this function takes the values)")
    if base is not None:
        for name, value in base.items():
            if name not in PARAMETERS:
                raise ParameterError(f"unknown parameter {name!r}; allowed: "
                                     + ", ".join(PARAMETERS))
            params[name] = value
    for name, value in (overrides or {}).items():
        if name not in PARAMETERS:
            raise ParameterError(f"unknown parameter {name!r}; allowed: "
                                 + ", ".join(PARAMETERS))
        params[name] = value
    for name, spec in PARAMETERS.items():
        params[name] = check_value(name, params[name], spec)
    if not params["P_0"] < params["P_x"] < params["P_m"]:
        raise ParameterError(
            f"parameters 'P_0', 'P_x', 'P_m': need P_0 < P_x < P_m so that the brake "
            f"lines satisfy k1 < k2; got P_0={params['P_0']}, P_x={params['P_x']}, "
            f"P_m={params['P_m']}")
    if params["dt"] > params["dt_ctrl"]:
        raise ParameterError(f"parameter 'dt': value {params['dt']} exceeds dt_ctrl="
                             f"{params['dt_ctrl']}; allowed: dt <= dt_ctrl")
    if params["dt_ctrl"] / params["dt"] > MAX_SUBSTEPS + 1e-9:
        raise ParameterError(f"parameter 'dt': value {params['dt']} needs more than "
                             f"{MAX_SUBSTEPS} steps per controller period dt_ctrl="
                             f"{params['dt_ctrl']}; allowed: dt >= dt_ctrl / {MAX_SUBSTEPS}")
    if params["t_max"] / params["dt_ctrl"] > MAX_PERIODS:
        raise ParameterError(f"parameters 't_max', 'dt_ctrl': t_max={params['t_max']} s at "
                             f"dt_ctrl={params['dt_ctrl']} s is more than {MAX_PERIODS} "
                             "controller periods; allowed: t_max / dt_ctrl <= "
                             f"{MAX_PERIODS}")
    if params["t_max"] <= params["t_brake"]:
        raise ParameterError(f"parameter 't_max': value {params['t_max']} must exceed "
                             f"t_brake={params['t_brake']}")
    if not params["v_stop"] < params["v_0"]:
        raise ParameterError(f"parameters 'v_stop', 'v_0': the run ends when the speed drops "
                             f"below v_stop={params['v_stop']}, which must be below the "
                             f"touchdown speed v_0={params['v_0']}; allowed: v_stop < v_0")
    if not params["R_h"] < params["R_w"]:
        raise ParameterError(f"parameters 'R_h', 'R_w': the hub radius R_h={params['R_h']} m "
                             f"must be below the unloaded tyre radius R_w={params['R_w']} m "
                             "(the tyre sits on the hub); allowed: R_h < R_w")
    lo, hi = params["I_min"], params["I_max"]
    if lo is not None and hi is not None and not lo < hi:
        raise ParameterError(f"parameters 'I_min', 'I_max': need I_min < I_max; got "
                             f"I_min={lo}, I_max={hi}")
    n = params["delay"] / params["dt_ctrl"]
    if abs(n - round(n)) > 1e-6:
        raise ParameterError(f"parameter 'delay': value {params['delay']} is not a whole number "
                             f"of controller periods dt_ctrl={params['dt_ctrl']}")
    return params


def second_order_valve(omega: float, zeta: float, dt: float) -> np.ndarray:
    """Exact zero-order-hold discretisation of P'' + 2 zeta omega P' + omega^2 P = omega^2 u.

    Returns ``[a00, a01, a10, a11, b0, b1]`` of ``x_{k+1} = A x_k + B u_k``
    with ``x = [P, P']``.
    """
    from scipy.linalg import expm

    Mx = np.zeros((3, 3))
    Mx[0, 1] = 1.0
    Mx[1, 0] = -omega * omega
    Mx[1, 1] = -2.0 * zeta * omega
    Mx[1, 2] = omega * omega
    E = expm(Mx * dt)
    return np.array([E[0, 0], E[0, 1], E[1, 0], E[1, 1], E[0, 2], E[1, 2]])


def pack(params: dict) -> np.ndarray:
    """Pack a resolved parameter dict into the float vector the kernels read."""
    p = np.zeros(N_PARAM)
    for name in _SLOTTED:
        spec, v = PARAMETERS[name], params[name]
        if spec.kind == "choice":
            p[INDEX[name]] = choice_code(name, v)
        elif v is None:
            p[INDEX[name]] = spec.none_value
        else:
            p[INDEX[name]] = v
    D, C, B = RUNWAYS[params["runway"]]
    p[INDEX["mu_D"]], p[INDEX["mu_C"]], p[INDEX["mu_B"]] = D, C, B
    p[INDEX["kappa"]] = 2.0 if params["kinetic_energy"] == "paper" else 1.0
    if params["valve"] == "second_order":
        p[INDEX["v2_a00"]:INDEX["v2_b1"] + 1] = second_order_valve(
            params["omega_valve"], params["zeta_valve"], params["dt_ctrl"])
    return p
