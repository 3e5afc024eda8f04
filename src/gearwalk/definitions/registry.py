"""The registry of what a run records and how it ends: the series' columns with their units,
the batches' lean columns, and the run statuses (their codes are the kernel's)."""

from __future__ import annotations

__all__ = ["STATUS", "COLUMNS", "COLUMN_UNITS", "LEAN_COLUMNS"]

# how a run ends (the kernel returns the index)
STATUS = ("ok", "t_max", "diverged", "no_braking", "bottomed", "overextended")
ST_OK, ST_TMAX, ST_DIV, ST_NOBRAKE, ST_BOTTOM, ST_OVEREXT = 0, 1, 2, 3, 4, 5
ST_FULL = -1  # internal: the record filled up before the run ended (it is run again, larger)
# a stroke this far below 0 (full extension) is beyond the strut's top-out stop [m]
OVEREXTENSION = 1.0e-3

# the series of a run, one row per controller period
COLUMNS = ("t", "x_f", "v_f", "z_f", "v_z", "lambda", "dlambda", "s", "ds", "sigma",
           "sigma_ref", "P_cmd", "P_b", "M_b", "v_w", "omega_t", "omega_w", "F_z", "f_x",
           "delta_t")
COLUMN_UNITS = {"t": "s", "x_f": "m", "v_f": "m/s", "z_f": "m", "v_z": "m/s",
                "lambda": "rad", "dlambda": "rad/s", "s": "m", "ds": "m/s", "sigma": "-",
                "sigma_ref": "-", "P_cmd": "MPa", "P_b": "MPa", "M_b": "N*m", "v_w": "m/s",
                "omega_t": "rad/s", "omega_w": "rad/s", "F_z": "N", "f_x": "N",
                "delta_t": "m"}
COL = {c: i for i, c in enumerate(COLUMNS)}
N_COL = len(COLUMNS)
(C_T, C_XF, C_VF, C_ZF, C_VZ, C_LAM, C_DLAM, C_S, C_DS, C_SIG, C_SREF, C_PCMD, C_PB, C_MB,
 C_VW, C_OMT, C_OMW, C_FZ, C_FX, C_DELTA) = range(N_COL)
# what batches record: the series the criteria are computed from
LEAN_COLUMNS = ("t", "x_f", "lambda", "sigma", "M_b")
N_LEAN = len(LEAN_COLUMNS)
L_T, L_XF, L_LAM, L_SIG, L_MB = range(N_LEAN)
