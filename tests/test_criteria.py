"""STFT amplitudes and criteria definitions on synthetic signals."""

import numpy as np
import pytest

import gearwalk as gw
from gearwalk.definitions.criteria import (
    C_AL,
    C_ALHF,
    C_ALMAX,
    C_AMBHF,
    C_LAM,
    C_REL,
    C_SMEAN,
    C_TLAM,
    C_TLIM,
    N_CRIT,
    settings_vector,
)
from gearwalk.kernel.criteria import criteria_kernel


@pytest.mark.parametrize("k", [3, 5, 8, 20, 100])
@pytest.mark.parametrize("amp", [0.01, 5000.0])
def test_sinusoid_at_a_bin_reads_its_amplitude(k, amp):
    fs = 1000.0
    f = k * fs / 512
    t = np.arange(5000) / fs
    x = 0.09 + amp * np.sin(2 * np.pi * f * t + 0.3)  # with an offset, as the gear walk has
    _, freqs, A = gw.stft_amplitude(x, fs)
    assert freqs[k] == pytest.approx(f)
    assert np.allclose(A[:, k], amp, rtol=1e-3)  # symmetric window: ~4e-5 off exact
    assert np.all(A[:, 0] < 1e-3 * amp)  # offset removed


def test_pair_fft_matches_numpy():
    rng = np.random.default_rng(1)
    x = rng.normal(size=3000)
    _, _, A = gw.stft_amplitude(x)
    w = np.hamming(512)
    seg = x[256:768] - x[256:768].mean()
    ref = 2 * np.abs(np.fft.rfft(seg * w)) / w.sum()
    ref[0] /= 2
    ref[-1] /= 2
    assert np.allclose(A[1], ref, rtol=1e-9, atol=1e-12)


def test_criteria_kernel_on_synthetic_series():
    fs = 1000.0
    n = 8000
    t = np.arange(n) / fs
    kb = 1000
    # gear walk: a decaying 4 Hz oscillation after brake onset plus a small 20 Hz ripple
    lam = np.where(t >= 1.0, 0.05 + 0.02 * np.exp(-(t - 1.0)) * np.sin(2 * np.pi * 3.90625 * (t - 1.0))
                   + 0.001 * np.sin(2 * np.pi * 19.53125 * t), 0.0)
    Mb = np.where(t >= 1.0, 20000 + 300 * np.sin(2 * np.pi * 11.71875 * t), 0.0)
    out = np.empty(N_CRIT)
    criteria_kernel(t, t * 10, lam, np.zeros(n), Mb, n, kb, 1.0 / fs, settings_vector(),
                    20300.0, out)
    assert out[C_LAM] == pytest.approx(lam[kb:].max())
    assert out[C_TLAM] == pytest.approx(t[kb + np.argmax(lam[kb:])])
    assert out[C_ALHF] == pytest.approx(0.001, rel=2e-2)  # only the 20 Hz ripple is >= 10 Hz
    assert out[C_AMBHF] == pytest.approx(300, rel=1e-3)
    assert out[C_ALMAX] > out[C_AL] > 0  # the decay makes later frames smaller
    # the regime, by hand: with M_sm = 20300 the torque 20000 + 300 sin(...) is at its limit
    # (>= 0.995 M_sm = 20198.5) where sin >= 0.66167: 27 % of each cycle, and falls in half
    # of every period; the slip is 0 throughout
    share = np.mean(Mb[kb:] >= 0.995 * 20300.0)
    assert out[C_TLIM] == pytest.approx(share) and 0.25 < share < 0.29
    falls = np.mean(Mb[kb + 1:] < Mb[kb:-1] - 1.0e-6 * 20300.0)
    assert out[C_REL] == pytest.approx(falls) and 0.45 < falls < 0.55
    assert out[C_SMEAN] == 0.0
    criteria_kernel(t, t * 10, lam, np.full(n, 0.1), Mb, n, kb, 1.0 / fs, settings_vector(),
                    float("nan"), out)  # no torque limit known: NaN, the slip still held
    assert np.isnan(out[C_TLIM]) and np.isnan(out[C_REL]) and out[C_SMEAN] == pytest.approx(0.1)
    # the mean slip is taken after the onset window (sigma_window = 2 s from t_brake)
    sig = np.where(t < 3.0, 0.8, 0.15)
    criteria_kernel(t, t * 10, lam, sig, Mb, n, kb, 1.0 / fs, settings_vector(), 1.0e9, out)
    assert out[C_SMEAN] == pytest.approx(0.15) and out[C_TLIM] == 0.0


def test_baseline_criteria_against_table2_and_section_3_3():
    # the study model's baseline against the paper's model (Table 2; measured: x_f -4.6 %,
    # sigma_max -0.1 %, lambda_max -3.2 %, M_b_max -0.1 %) and the constraint references of
    # Section 3.3 (A_lambda_max -12 %, A_Mb_max -10 %), within what the report calls reproduced
    from gearwalk.definitions.paper import REFERENCES, TABLE2

    c = gw.criteria(gw.simulate())
    for k in ("x_f", "sigma_max", "lambda_max", "M_b_max"):
        assert c[k] == pytest.approx(TABLE2[k]["model"], rel=0.05), k
    assert c["A_lambda_max"] == pytest.approx(REFERENCES["A_lambda_max0"], rel=0.15)
    assert c["A_Mb_max"] == pytest.approx(REFERENCES["A_Mb_max0"], rel=0.15)
    # invariants: each amplitude at most its frame maximum; the hf parts far below it; a
    # decelerating roll covers between half and all of v_0 t_stop
    assert c["A_lambda"] <= c["A_lambda_max"] and 0 < c["A_lambda_hf"] < 0.2 * c["A_lambda_max"]
    assert 0 < c["A_Mb_hf"] < c["A_Mb_max"] < c["M_b_max"]
    assert 0.5 * 77.0 * c["t_stop"] < c["x_f"] < 77.0 * c["t_stop"]
    assert c["status"] == "ok"


def test_bad_criteria_settings():
    with pytest.raises(ValueError, match="window"):
        settings_vector({"window": 500})
    with pytest.raises(ValueError, match="unknown criteria setting 'fmin'"):
        settings_vector({"fmin": 1.0})
