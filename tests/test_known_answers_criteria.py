"""The criteria and the STFT (gearwalk.definitions.criteria's settings, gearwalk.kernel.criteria,
its compiled kernel included) against known answers: sinusoids of known amplitude and
frequency, and every criterion of random series against the definitions of the module's
docstring written out anew with NumPy's FFT (short windows, so that the kernel's mutants run
quickly as Python: bench/mutation.py)."""

import math

import numpy as np
import pytest

import gearwalk as gw
from gearwalk.core.errors import InputError
from gearwalk.definitions.criteria import CRITERIA, DEFAULT_SETTINGS, N_CRIT, settings_vector
from gearwalk.kernel.criteria import (
    _fft_inplace,
    _stft_pair,
    criteria_from_series,
    criteria_kernel,
)


def spectra(x, k0, n, nwin, hop):
    """Reference STFT: mean-removed, symmetric-Hamming frames, ``2 |X_k| / sum(w)`` with the
    zero and Nyquist bins halved; the frames' start indices."""
    w = np.hamming(nwin)
    starts = list(range(k0, n - nwin + 1, hop))
    out = []
    for a in starts:
        seg = x[a:a + nwin] - x[a:a + nwin].mean()
        A = 2.0 * np.abs(np.fft.rfft(seg * w)) / w.sum()
        A[0] /= 2.0
        A[-1] /= 2.0
        out.append(A)
    return np.array(out).reshape(len(starts), nwin // 2 + 1), starts


def reference(t, xf, lam, sig, Mb, kb, dt, s, M_sm):
    """Every criterion by the definitions of gearwalk.kernel.criteria's docstring."""
    n = len(t)
    nwin, hop = s["window"], s["window"] - s["overlap"]
    out = dict.fromkeys(CRITERIA, np.nan)
    out["x_f"], out["t_stop"] = xf[-1], t[-1]
    if kb >= n:
        return out
    i = int(np.argmax(lam[kb:]))  # the first of equal peaks
    out["lambda_max"], out["t_lambda_max"] = lam[kb + i], t[kb + i]
    ks = kb + int(round(s["sigma_window"] / dt))
    out["sigma_max"] = sig[kb:ks + 1].max()
    out["M_b_max"] = max(0.0, Mb[kb:].max())
    if np.isfinite(M_sm):
        out["torque_limited"] = np.mean(Mb[kb:] >= 0.995 * M_sm)
        out["releasing"] = np.sum(np.diff(Mb[kb:]) < -1e-6 * M_sm) / max(n - kb - 1, 1)
    out["sigma_mean"] = sig[ks + 1:].mean() if n > ks + 1 else np.nan
    L, starts = spectra(lam, kb, n, nwin, hop)
    M, _ = spectra(Mb, kb, n, nwin, hop)
    df = 1.0 / dt / nwin
    klo = math.ceil(s["f_low"] / df - 1e-9)
    khi = max(math.ceil(s["f_high"] / df - 1e-9), klo)
    late = np.array([t[a] >= out["t_lambda_max"] - 1e-12 for a in starts], dtype=bool)
    top = lambda a: float(a.max()) if a.size else 0.0  # noqa: E731
    out["A_lambda_max"], out["A_Mb_max"] = top(L[:, klo:]), top(M[:, klo:])
    out["A_lambda"] = top(L[late][:, klo:])
    out["A_lambda_hf"], out["A_Mb_hf"] = top(L[:, khi:]), top(M[:, khi:])
    return out


def series(n, kb, dt, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    tb = t - t[min(kb, n - 1)]
    lam = (0.05 + 0.02 * np.exp(-tb) * np.sin(2 * np.pi * 4.0 * tb)
           + 0.003 * rng.normal(size=n))
    Mb = 2.0e4 + 500.0 * np.sin(2 * np.pi * 11.0 * t) + 300.0 * rng.normal(size=n)
    Mb[: kb // 2] = -5.0  # below zero before braking: not read
    sig = np.abs(0.2 + 0.1 * rng.normal(size=n))
    return t, 10.0 * t, lam, sig, Mb


CASES = [  # n, k_brake, dt, settings
    (700, 100, 0.01, {"window": 64, "overlap": 32}),
    (700, 100, 0.01, {"window": 64, "overlap": 0, "f_low": 3.2, "f_high": 10.9375}),
    (650, 37, 0.01, {"window": 32, "overlap": 24, "f_low": 0.0, "f_high": 20.0,
                     "sigma_window": 0.5}),
    (500, 10, 0.02, {"window": 128, "overlap": 100, "f_low": 1.0, "f_high": 4.0,
                     "sigma_window": 9.0}),
    (300, 120, 0.01, {"window": 256, "overlap": 128}),  # braked for less than a window
]


@pytest.mark.parametrize("n, kb, dt, s", CASES)
def test_every_criterion_against_its_definition(n, kb, dt, s):
    t, xf, lam, sig, Mb = series(n, kb, dt, seed=n + kb)
    M_sm = 2.03e4
    got = criteria_from_series(t, xf, lam, sig, Mb, kb, dt, s, M_sm=M_sm)
    ref = reference(t, xf, lam, sig, Mb, kb, dt, {**DEFAULT_SETTINGS, **s},
                    M_sm)
    assert list(got) == list(CRITERIA)
    for k in CRITERIA:
        assert got[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-12, nan_ok=True), k
    assert 0.0 < got["torque_limited"] < 0.5 and 0.2 < got["releasing"] < 0.8


def test_a_short_run_a_run_stopped_before_braking_and_no_samples():
    t, xf, lam, sig, Mb = series(300, 120, 0.01, seed=1)
    got = criteria_from_series(t, xf, lam, sig, Mb, 120, 0.01, {"window": 256, "overlap": 0})
    assert got["A_lambda_max"] == got["A_Mb_max"] == got["A_lambda"] == 0.0  # no whole frame
    assert got["A_lambda_hf"] == got["A_Mb_hf"] == 0.0
    assert np.isnan(got["torque_limited"]) and np.isnan(got["releasing"])  # no M_sm given
    assert np.isnan(got["sigma_mean"])  # the run ends inside the 2 s onset window
    got = criteria_from_series(t, xf, lam, sig, Mb, 300, 0.01)
    assert got["x_f"] == xf[-1] and got["t_stop"] == t[-1]
    assert all(np.isnan(got[k]) for k in CRITERIA if k not in ("x_f", "t_stop"))
    out = np.zeros(N_CRIT)
    criteria_kernel(t, xf, lam, sig, Mb, 0, 120, 0.01, settings_vector(), 1.0, out)
    assert np.isnan(out).all()
    got = criteria_from_series(t[:1], xf[:1], lam[:1], sig[:1], Mb[:1], 0.0, 0.01)
    assert got["lambda_max"] == lam[0] and got["t_lambda_max"] == 0.0 and got["M_b_max"] == \
        max(Mb[0], 0.0)
    assert got["torque_limited"] != got["torque_limited"]  # NaN without M_sm


def test_peaks_ties_windows_and_limits_by_hand():
    n, kb, dt = 400, 50, 0.01
    t = np.arange(n) * dt
    lam = np.zeros(n)
    lam[10] = 9.0  # before braking: not read
    lam[[150, 250]] = 0.3  # two equal peaks: the first is t_lambda_max
    sig = np.full(n, 0.1)
    sig[49] = 5.0  # before the onset
    sig[250] = 0.9  # the last sample of the 2 s window (k_brake + 200)
    sig[251] = 0.95  # the first after it: in sigma_mean only
    Mb = np.full(n, -1.0)
    Mb[60:100] = 100.0  # at its limit M_sm = 100 for 40 of the 350 braked samples
    Mb[100] = 99.9  # 0.995 M_sm = 99.5: still at the limit
    Mb[101] = 99.4  # below it
    got = criteria_from_series(t, 10 * t, lam, sig, Mb, kb, dt, {"window": 64, "overlap": 32}, M_sm=100.0)
    assert got["lambda_max"] == 0.3 and got["t_lambda_max"] == pytest.approx(1.5)
    assert got["sigma_max"] == 0.9 and got["M_b_max"] == 100.0
    assert got["sigma_mean"] == pytest.approx((0.95 + 0.1 * 148) / 149)
    assert got["torque_limited"] == pytest.approx(41 / 350)
    # falls: 100 -> 99.9, 99.9 -> 99.4, 99.4 -> -1 (a fall of 1e-6 M_sm or less is none)
    assert got["releasing"] == pytest.approx(3 / 349)
    Mb2 = Mb.copy()
    Mb2[102:] = 99.4 - 0.5e-4  # a fall of 5e-5, below 1e-6 x M_sm = 1e-4
    got = criteria_from_series(t, 10 * t, lam, sig, Mb2, kb, dt, {"window": 64, "overlap": 32}, M_sm=100.0)
    assert got["releasing"] == pytest.approx(2 / 349)
    got = criteria_from_series(t, 10 * t, -1.0 - lam, sig, Mb, kb, dt, {"window": 64, "overlap": 32})
    assert got["lambda_max"] == -1.0 and got["t_lambda_max"] == pytest.approx(0.5)


def test_sinusoids_of_known_amplitude_and_frequency_in_the_criteria():
    # 100 Hz sampling, 64-sample frames: bins of 1.5625 Hz; f_low 2 Hz (bin 2 on), f_high
    # 10 Hz (bin 7 on). Gear walk: 0.01 rad at bin 4 (6.25 Hz) and 0.002 rad at bin 12
    # (18.75 Hz); torque: 400 N m at bin 5, 70 N m at bin 9 (14.06 Hz)
    n, kb, dt = 64 * 12 + 30, 30, 0.01
    t = np.arange(n) * dt
    f = lambda k: k / (64 * dt)  # noqa: E731
    lam = 0.08 + 0.01 * np.sin(2 * np.pi * f(4) * t + 0.4) + 0.002 * np.cos(2 * np.pi * f(12) * t)
    Mb = 2e4 + 400.0 * np.sin(2 * np.pi * f(5) * t) + 70.0 * np.sin(2 * np.pi * f(9) * t + 1.0)
    got = criteria_from_series(t, t, lam, np.zeros(n), Mb, kb, dt, {"window": 64, "overlap": 32})
    # the symmetric Hamming window reads a bin's sinusoid within 1e-3 of its amplitude
    assert got["A_lambda_max"] == pytest.approx(0.01, rel=2e-3)
    assert got["A_lambda_hf"] == pytest.approx(0.002, rel=2e-2)
    assert got["A_Mb_max"] == pytest.approx(400.0, rel=2e-3)
    assert got["A_Mb_hf"] == pytest.approx(70.0, rel=2e-2)
    # every frame starts before the peak (t_lambda_max) or after: A_lambda takes the later
    assert 0.0 < got["A_lambda"] <= got["A_lambda_max"]
    times, freqs, A = gw.stft_amplitude(lam, fs=100.0, window=64, overlap=32, t0=-0.5)
    assert freqs[4] == pytest.approx(6.25) and freqs[-1] == pytest.approx(50.0)
    assert len(freqs) == 33 and len(times) == A.shape[0] == (n - 64) // 32 + 1
    assert times[0] == pytest.approx(-0.5 + 0.32) and times[1] - times[0] == pytest.approx(0.32)
    np.testing.assert_allclose(A[:, 4], 0.01, rtol=2e-3)
    np.testing.assert_allclose(A[:, 12], 0.002, rtol=2e-2)
    assert A[:, 0].max() < 1e-4  # the offset removed
    times, freqs, A = gw.stft_amplitude(lam[:40], fs=100.0, window=64, overlap=32)
    assert A.shape == (0, 33) and len(times) == 0 and len(freqs) == 33


def test_the_pair_fft_gives_both_signals_spectra():
    rng = np.random.default_rng(5)
    x, y = rng.normal(size=400), 3.0 + rng.normal(size=400)
    for nwin, hop, k0, n in ((32, 16, 0, 400), (64, 48, 7, 300), (16, 16, 3, 51)):
        nb = nwin // 2 + 1
        ax, ay = np.zeros((50, nb)), np.zeros((50, nb))
        nfr = _stft_pair(x, y, k0, n, nwin, hop, ax, ay)
        X, starts = spectra(x, k0, n, nwin, hop)
        Y, _ = spectra(y, k0, n, nwin, hop)
        assert nfr == len(starts)
        np.testing.assert_allclose(ax[:nfr], X, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ay[:nfr], Y, rtol=1e-9, atol=1e-12)
        assert not ax[nfr:].any() and not ay[nfr:].any()
    # no more frames than the arrays hold
    ax, ay = np.zeros((2, 17)), np.zeros((2, 17))
    assert _stft_pair(x, y, 0, 400, 32, 16, ax, ay) == 2
    assert _stft_pair(x, y, 0, 31, 32, 16, ax, ay) == 0


def test_the_in_place_fft_is_the_dft():
    rng = np.random.default_rng(2)
    for n in (2, 4, 8, 32):
        z = rng.normal(size=n) + 1j * rng.normal(size=n)
        re, im = z.real.copy(), z.imag.copy()
        k = np.arange(n // 2)
        _fft_inplace(re, im, np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n))
        np.testing.assert_allclose(re + 1j * im, np.fft.fft(z), rtol=1e-12, atol=1e-12)


def test_settings_vector_values_and_refusals():
    np.testing.assert_array_equal(settings_vector(), [512, 256, 2.0, 10.0, 2.0])
    np.testing.assert_array_equal(settings_vector({"window": 8, "overlap": 7, "f_low": 0,
                                                   "f_high": 0.5, "sigma_window": 1.5}),
                                  [8, 7, 0.0, 0.5, 1.5])
    np.testing.assert_array_equal(settings_vector({"window": 16.0, "overlap": 0}),
                                  [16, 0, 2.0, 10.0, 2.0])
    for bad, msg in (({"windows": 8}, "unknown criteria setting 'windows'; allowed: window, "
                                      "overlap, f_low, f_high, sigma_window"),
                     ({"window": 4}, "'window': value 4 must be a power of two >= 8"),
                     ({"window": 24}, "'window': value 24 must be a power of two >= 8"),
                     ({"overlap": 512}, "'overlap': value 512 must be in [0, window)"),
                     ({"overlap": -1}, "'overlap': value -1 must be in [0, window)"),
                     ({"f_low": 10.0}, "values 10.0, 10.0; allowed: 0 <= f_low < f_high"),
                     ({"f_low": -1.0}, "values -1.0, 10.0; allowed: 0 <= f_low < f_high")):
        with pytest.raises(InputError) as e:
            settings_vector(bad)
        assert msg in str(e.value)


def _amp(seg):
    """A frame's amplitudes by NumPy: mean removed, symmetric Hamming, 2|X|/sum(w), the
    zero and Nyquist bins halved."""
    w = np.hamming(len(seg))
    A = 2.0 * np.abs(np.fft.rfft((seg - seg.mean()) * w)) / w.sum()
    A[0] /= 2.0
    A[-1] /= 2.0
    return A


def test_regime_and_slip_windows_at_their_edges():
    n, kb, dt = 260, 50, 0.01
    t = np.arange(n) * dt
    sig = np.full(n, 0.1)
    Mb = np.full(n, 50.0)
    Mb[kb - 1] = 100.0  # the sample before the onset is higher: no release counted from it
    Mb[kb + 10] = 99.5  # exactly 0.995 M_sm: at the limit
    got = criteria_from_series(t, t, np.zeros(n), sig, Mb, kb, dt, {"window": 64,
                                                                     "overlap": 32},
                               M_sm=100.0)
    assert got["torque_limited"] == pytest.approx(1 / 210)
    assert got["releasing"] == pytest.approx(1 / 209)  # the fall from 99.5 at kb + 11
    # two braked samples, one fall: releasing 1 / 1
    got = criteria_from_series(t[:52], t[:52], np.zeros(52), sig[:52],
                               np.r_[np.zeros(50), 10.0, 5.0], kb, dt, M_sm=100.0)
    assert got["releasing"] == 1.0
    # sigma_mean: the samples after k_brake + 200 (the 2 s window); one of them, or none
    ks = kb + 200
    s = sig.copy()
    s[ks + 1] = 0.7
    got = criteria_from_series(t[:ks + 2], t[:ks + 2], np.zeros(ks + 2), s[:ks + 2],
                               Mb[:ks + 2], kb, dt)
    assert got["sigma_mean"] == pytest.approx(0.7)
    for m in (ks + 1, ks):
        got = criteria_from_series(t[:m], t[:m], np.zeros(m), s[:m], Mb[:m], kb, dt)
        assert np.isnan(got["sigma_mean"])


def test_stft_frames_and_bins_at_their_edges():
    # exactly one window of samples: one frame
    x = np.sin(2 * np.pi * 4 * np.arange(64) / 64)
    times, freqs, A = gw.stft_amplitude(x, fs=100.0, window=64, overlap=32)
    assert A.shape == (1, 33)
    np.testing.assert_allclose(A[0], _amp(x), rtol=1e-9, atol=1e-12)
    # f_low exactly on bin 4 (6.25 Hz at 100 Hz, 64 samples): bin 4 is read
    n, kb, dt = 64 * 6, 0, 0.01
    t = np.arange(n) * dt
    lam = 0.01 * np.sin(2 * np.pi * 6.25 * t)
    got = criteria_from_series(t, t, lam, np.zeros(n), np.zeros(n), kb, dt,
                               {"window": 64, "overlap": 32, "f_low": 6.25, "f_high": 20.0})
    assert got["A_lambda_max"] == pytest.approx(0.01, rel=2e-3)


def test_a_lambda_takes_the_frame_that_starts_at_the_peak():
    # one spike at k_brake + 32, the start of the second frame (hop 32): that frame and the
    # later ones count for A_lambda, the first frame (which holds the spike too) does not
    n, kb, dt = 256, 10, 0.01
    t = np.arange(n) * dt
    lam = np.zeros(n)
    lam[kb + 32] = 1.0
    got = criteria_from_series(t, t, lam, np.zeros(n), np.zeros(n), kb, dt,
                               {"window": 64, "overlap": 32, "f_low": 0.0, "f_high": 20.0})
    assert got["t_lambda_max"] == t[kb + 32]
    frame1 = _amp(lam[kb + 32:kb + 96])
    assert got["A_lambda"] == pytest.approx(frame1.max(), rel=1e-9)
    assert got["A_lambda"] < got["A_lambda_max"] == pytest.approx(_amp(lam[kb:kb + 64]).max())
