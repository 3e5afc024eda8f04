"""Performance criteria of Section 3, from time series and the STFT.

Definitions (all over the braking phase ``t >= t_brake`` unless stated):

``x_f`` [m]
    Fuselage position when the run stops (``x_f' < v_stop``).
``sigma_max`` [-]
    Peak slip in ``[t_brake, t_brake + sigma_window]`` (2 s): the overshoot
    after brake onset that Table 2 reports.
``lambda_max`` [rad]
    Peak gear-walk angle during braking; ``t_lambda_max`` is its time.
``M_b_max`` [N*m]
    Peak brake torque.
STFT amplitudes
    The signal from brake onset, sampled at the controller rate (1 kHz), is cut
    into frames of ``window`` = 512 samples with ``overlap`` = 256 (MATLAB's
    ``spectrogram`` defaults the paper used: nfft = 512, symmetric Hamming
    window, incomplete trailing frames dropped). Each frame's mean is removed
    (the offset near 0 Hz, which the paper's Fig. 6 leaves out), the frame is
    windowed, and the single-sided amplitude is ``2 |X_k| / sum(w)``, so that a
    sinusoid of amplitude A at a bin frequency reads A. Bins below ``f_low``
    (2 Hz, the paper's Fig. 6 axis) are ignored.
``A_lambda_max``, ``A_Mb_max``
    Largest amplitude over all frames and bins ``>= f_low``; the baseline's
    values are the references A_lambda_max0 and A_Mb_max0 of Eqs. 16-18.
``A_lambda`` [rad]
    Largest gear-walk amplitude in the frames that start at or after
    ``t_lambda_max`` ("the rest maximum amplitude following the first peak").
``A_lambda_hf`` [rad], ``A_Mb_hf`` [N*m]
    Largest amplitude over all frames at bins ``>= f_high`` (10 Hz).

The braking regime (not the paper's: whether the anti-skid regulates at all, without which
the criteria above describe a brake held at its limit, not gear walk under anti-skid):

``torque_limited`` [-]
    Share of the braked roll's controller periods with the brake torque at its limit,
    ``M_b >= 0.995 M_sm`` (Eq. 12's saturation).
``releasing`` [-]
    Share of the braked roll's periods in which the brake torque falls (by more than 1e-6
    of ``M_sm``): the anti-skid releasing the brake.
``sigma_mean`` [-]
    Mean slip after the onset window (``sigma_window`` after ``t_brake``) to the stop: the
    slip the loop holds, against its target ``sigma_m``.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError

__all__ = ["CRITERIA", "CRITERIA_UNITS", "DEFAULT_SETTINGS", "settings_vector"]

CRITERIA = ("x_f", "sigma_max", "lambda_max", "M_b_max", "A_lambda", "A_lambda_hf",
            "A_Mb_hf", "A_lambda_max", "A_Mb_max", "t_lambda_max", "t_stop",
            "torque_limited", "releasing", "sigma_mean")


CRITERIA_UNITS = {"x_f": "m", "sigma_max": "-", "lambda_max": "rad", "M_b_max": "N*m",
                  "A_lambda": "rad", "A_lambda_hf": "rad", "A_Mb_hf": "N*m",
                  "A_lambda_max": "rad", "A_Mb_max": "N*m", "t_lambda_max": "s",
                  "t_stop": "s", "torque_limited": "-", "releasing": "-", "sigma_mean": "-"}


N_CRIT = len(CRITERIA)


(C_XF, C_SIGMA, C_LAM, C_MB, C_AL, C_ALHF, C_AMBHF, C_ALMAX, C_AMBMAX, C_TLAM, C_TSTOP,
 C_TLIM, C_REL, C_SMEAN) = range(N_CRIT)


# the brake torque counts as at its limit from this share of M_sm on
TORQUE_LIMIT_SHARE = 0.995


DEFAULT_SETTINGS = {"window": 512, "overlap": 256, "f_low": 2.0, "f_high": 10.0,
                    "sigma_window": 2.0}


def settings_vector(settings: dict | None = None) -> np.ndarray:
    """Pack criteria settings into ``[window, overlap, f_low, f_high, sigma_window]``."""
    s = dict(DEFAULT_SETTINGS)
    for k, v in (settings or {}).items():
        if k not in s:
            raise InputError(f"unknown criteria setting {k!r}; allowed: {', '.join(s)}")
        s[k] = v
    w = int(s["window"])
    if w < 8 or w & (w - 1):
        raise InputError(f"criteria setting 'window': value {w} must be a power of two >= 8")
    if not 0 <= int(s["overlap"]) < w:
        raise InputError(f"criteria setting 'overlap': value {s['overlap']} must be in [0, window)")
    if not 0 <= float(s["f_low"]) < float(s["f_high"]):
        raise InputError(f"criteria settings 'f_low', 'f_high': values {s['f_low']}, "
                         f"{s['f_high']}; allowed: 0 <= f_low < f_high")
    return np.array([w, int(s["overlap"]), float(s["f_low"]), float(s["f_high"]),
                     float(s["sigma_window"])])
