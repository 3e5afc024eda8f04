"""The criteria computed from a run's series (:mod:`gearwalk.definitions.criteria` defines
them): the compiled STFT and the criteria kernel the batches call, and
:func:`criteria_from_series` for any recorded series."""

from __future__ import annotations

import math

import numpy as np

from ..core.cache import njit
from ..definitions.criteria import (
    C_AL,
    C_ALHF,
    C_ALMAX,
    C_AMBHF,
    C_AMBMAX,
    C_LAM,
    C_MB,
    C_REL,
    C_SIGMA,
    C_SMEAN,
    C_TLAM,
    C_TLIM,
    C_TSTOP,
    C_XF,
    CRITERIA,
    N_CRIT,
    TORQUE_LIMIT_SHARE,
    settings_vector,
)

__all__ = ["criteria_kernel", "criteria_from_series", "stft_amplitude"]


@njit
def _fft_inplace(re, im, cos_t, sin_t):
    """Iterative radix-2 FFT of ``re + i im`` (length a power of two)."""
    n = re.size
    j = 0
    for i in range(1, n):
        bit = n >> 1
        while j & bit:
            j ^= bit
            bit >>= 1
        j |= bit
        if i < j:
            re[i], re[j] = re[j], re[i]
            im[i], im[j] = im[j], im[i]
    size = 2
    while size <= n:
        half = size >> 1
        step = n // size
        for k in range(half):  # the twiddle once per k, the butterflies that share it
            wr = cos_t[k * step]
            wi = -sin_t[k * step]
            for a in range(k, n, size):
                b = a + half
                tr = wr * re[b] - wi * im[b]
                ti = wr * im[b] + wi * re[b]
                re[b] = re[a] - tr
                im[b] = im[a] - ti
                re[a] += tr
                im[a] += ti
        size <<= 1


@njit
def _stft_pair(x, y, k0, n, nwin, hop, amp_x, amp_y):
    """STFT amplitudes of two real signals at once (one complex FFT per frame).

    ``x[k0:n]`` and ``y[k0:n]`` are framed; ``amp_x``/``amp_y`` of shape
    (frames, nwin//2 + 1) are filled. Returns the number of frames.
    """
    nfr = 0
    if n - k0 >= nwin:
        nfr = (n - k0 - nwin) // hop + 1
    nfr = min(nfr, amp_x.shape[0])
    w = np.empty(nwin)
    wsum = 0.0
    for i in range(nwin):
        w[i] = 0.54 - 0.46 * math.cos(2.0 * math.pi * i / (nwin - 1))
        wsum += w[i]
    cos_t = np.empty(nwin // 2)
    sin_t = np.empty(nwin // 2)
    for i in range(nwin // 2):
        cos_t[i] = math.cos(2.0 * math.pi * i / nwin)
        sin_t[i] = math.sin(2.0 * math.pi * i / nwin)
    re = np.empty(nwin)
    im = np.empty(nwin)
    scale = 1.0 / wsum  # 2|X|/sum(w) for X, and the 1/2 of the pair split
    for fr in range(nfr):
        a = k0 + fr * hop
        mx = 0.0
        my = 0.0
        for i in range(nwin):
            mx += x[a + i]
            my += y[a + i]
        mx /= nwin
        my /= nwin
        for i in range(nwin):
            re[i] = (x[a + i] - mx) * w[i]
            im[i] = (y[a + i] - my) * w[i]
        _fft_inplace(re, im, cos_t, sin_t)
        for k in range(nwin // 2 + 1):
            kk = (nwin - k) % nwin
            # X_k = (Z_k + conj Z_{n-k}) / 2 ; Y_k = (Z_k - conj Z_{n-k}) / 2i
            xr = re[k] + re[kk]
            xi = im[k] - im[kk]
            yr = im[k] + im[kk]
            yi = re[kk] - re[k]
            f = scale if 0 < k < nwin // 2 else 0.5 * scale
            amp_x[fr, k] = f * math.sqrt(xr * xr + xi * xi)
            amp_y[fr, k] = f * math.sqrt(yr * yr + yi * yi)
    return nfr


@njit
def criteria_kernel(t, x_f, lam, sigma, M_b, n, k_brake, dt_ctrl, settings, M_sm, out):
    """Compute every criterion from recorded series (indices ``< n``) into ``out``
    (``M_sm``: the brake's torque limit, NaN when unknown)."""
    nwin = int(settings[0])
    hop = nwin - int(settings[1])
    f_low = settings[2]
    f_high = settings[3]
    sig_win = settings[4]
    for i in range(out.size):
        out[i] = np.nan
    if n < 1:
        return
    out[C_XF] = x_f[n - 1]
    out[C_TSTOP] = t[n - 1]
    if k_brake >= n:  # stopped before braking: nothing else is defined
        return
    lmax = -np.inf
    tl = t[k_brake]
    smax = -np.inf
    mbmax = 0.0
    k_sig_end = k_brake + int(round(sig_win / dt_ctrl))
    for k in range(k_brake, n):
        if lam[k] > lmax:
            lmax = lam[k]
            tl = t[k]
        if k <= k_sig_end and sigma[k] > smax:
            smax = sigma[k]
        if M_b[k] > mbmax:
            mbmax = M_b[k]
    out[C_LAM] = lmax
    out[C_TLAM] = tl
    out[C_SIGMA] = smax
    out[C_MB] = mbmax
    # the braking regime: torque at its limit, torque falling, slip held after the onset
    n_lim = 0
    n_rel = 0
    for k in range(k_brake, n):
        if M_b[k] >= TORQUE_LIMIT_SHARE * M_sm:
            n_lim += 1
        if k > k_brake and M_b[k] < M_b[k - 1] - 1.0e-6 * M_sm:
            n_rel += 1
    out[C_TLIM] = n_lim / (n - k_brake) if math.isfinite(M_sm) else np.nan
    out[C_REL] = n_rel / max(n - k_brake - 1, 1) if math.isfinite(M_sm) else np.nan
    s_sum = 0.0
    for k in range(k_sig_end + 1, n):
        s_sum += sigma[k]
    out[C_SMEAN] = s_sum / (n - k_sig_end - 1) if n > k_sig_end + 1 else np.nan

    nfr_max = max((n - k_brake - nwin) // hop + 1, 0)
    nb = nwin // 2 + 1
    amp_l = np.zeros((max(nfr_max, 1), nb))
    amp_m = np.zeros((max(nfr_max, 1), nb))
    nfr = _stft_pair(lam, M_b, k_brake, n, nwin, hop, amp_l, amp_m)
    fs = 1.0 / dt_ctrl
    df = fs / nwin
    k_lo = int(math.ceil(f_low / df - 1e-9))
    k_hi = int(math.ceil(f_high / df - 1e-9))
    al = 0.0
    almax = 0.0
    alhf = 0.0
    ambmax = 0.0
    ambhf = 0.0
    for fr in range(nfr):
        t_start = t[k_brake + fr * hop]
        for k in range(k_lo, nb):
            a = amp_l[fr, k]
            m = amp_m[fr, k]
            if a > almax:
                almax = a
            if m > ambmax:
                ambmax = m
            if t_start >= tl - 1e-12 and a > al:
                al = a
            if k >= k_hi:
                if a > alhf:
                    alhf = a
                if m > ambhf:
                    ambhf = m
    out[C_AL] = al
    out[C_ALMAX] = almax
    out[C_ALHF] = alhf
    out[C_AMBMAX] = ambmax
    out[C_AMBHF] = ambhf


def stft_amplitude(signal, fs=1000.0, window=512, overlap=256, t0=0.0):
    """Single-sided STFT amplitude spectrogram, as used by the criteria.

    Parameters
    ----------
    signal : array_like
        Real samples at rate ``fs`` [Hz].
    fs : float
        Sampling rate [Hz].
    window, overlap : int
        Frame length (a power of two) and overlap, in samples.
    t0 : float
        Time of the first sample [s].

    Returns
    -------
    times : ndarray
        Centre time of each frame [s].
    freqs : ndarray
        Bin frequencies [Hz].
    amplitude : ndarray, shape (frames, window//2 + 1)
        ``2 |X_k| / sum(w)`` of the mean-removed, Hamming-windowed frames.
    """
    x = np.ascontiguousarray(signal, dtype=float)
    hop = window - overlap
    nfr = max((x.size - window) // hop + 1, 0)
    amp = np.zeros((max(nfr, 1), window // 2 + 1))
    dummy = np.zeros((max(nfr, 1), window // 2 + 1))
    nfr = _stft_pair(x, np.zeros_like(x), 0, x.size, window, hop, amp, dummy)
    times = t0 + (np.arange(nfr) * hop + window / 2) / fs
    freqs = np.arange(window // 2 + 1) * fs / window
    return times, freqs, amp[:nfr]


def criteria_from_series(t, x_f, lam, sigma, M_b, k_brake: int, dt_ctrl: float,
                         settings: dict | None = None, M_sm: float = float("nan")) -> dict:
    """Every criterion from recorded series (one sample per controller period).

    Parameters
    ----------
    t, x_f, lam, sigma, M_b : array_like
        Time [s], fuselage position [m], gear-walk angle [rad], slip [-] and
        brake torque [N*m].
    k_brake : int
        Index of the brake onset (:func:`gearwalk.definitions.parameters.brake_index`).
    dt_ctrl : float
        Sampling period [s].
    settings : dict, optional
        As for :func:`criteria`.
    M_sm : float
        The brake's torque limit [N*m] (NaN: ``torque_limited`` and ``releasing`` are NaN).

    Returns
    -------
    dict
        ``{name: float}`` for every name of :data:`CRITERIA`.
    """
    cols = [np.ascontiguousarray(a, dtype=float) for a in (t, x_f, lam, sigma, M_b)]
    out = np.empty(N_CRIT)
    criteria_kernel(*cols, cols[0].size, int(k_brake), float(dt_ctrl), settings_vector(settings),
                    float(M_sm), out)
    return {name: float(out[i]) for i, name in enumerate(CRITERIA)}


