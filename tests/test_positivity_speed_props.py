"""The cheaper eigenproblems of the positivity test agree with the full pencil.

:func:`gfs.algorithm.level_crossings` solves an n x n Chebyshev (colleague) problem for
an FIR summand and a 2n x 2n symplectic one otherwise; the spectrum minimum
starts from a polished grid point and needs one eigenproblem to prove it.
These tests compare each against the (2n+1)-square pencil and a dense grid.
"""

import numpy as np
import pytest
import scipy.linalg as sla
import control as ct

import gfs_control as gfs
from gfs_control.pipeline import positivity as pos

DENSE = np.linspace(0.0, np.pi, 200001)


def _summand(seed, n, fir=False, shift=0.0):
    rng = np.random.default_rng(seed)
    if fir:
        basis = gfs.fir(n)
    else:
        r = rng.uniform(0.1, 0.95, n // 2)
        a = rng.uniform(0.0, np.pi, n // 2)
        poles = np.r_[r * np.exp(1j * a), r * np.exp(-1j * a)]
        if n % 2:
            poles = np.r_[poles, rng.uniform(-0.9, 0.9)]
        basis = gfs.takenaka_malmquist(poles)
    c = rng.standard_normal(len(basis) + 1) * 0.5 ** np.arange(len(basis) + 1)
    c[0] += 1.0 + shift
    return gfs.algorithm.spectral_summand(basis, c)


def _pencil_minimum(H, rtol=1e-12, maxiter=100):
    """Level-set iteration on the full pencil only, from a dense grid."""
    A, B, C, D = pos._abcd(H)
    S = gfs.algorithm.summand_spectrum(H, DENSE)
    k = int(np.argmin(S))
    best = float(S[k])
    for _ in range(maxiter):
        cross = pos._pencil_crossings(A, B, C, D, best, reduce=False)
        pts = np.unique(np.r_[0.0, cross, np.pi])
        mids = (pts[:-1] + pts[1:]) / 2.0
        mv = gfs.algorithm.summand_spectrum(H, mids)
        if mv.min() < best - rtol * np.abs(S).max():
            best = float(mv.min())
        else:
            break
    return best, S


def _same_angles(a, b, tol=1e-6):
    a, b = np.unique(np.round(a, 9)), np.unique(np.round(b, 9))
    assert a.size == b.size, (a, b)
    np.testing.assert_allclose(a, b, atol=tol)


@pytest.mark.parametrize("fir", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_minimum_agrees_with_pencil_and_dense_grid(seed, fir):
    H = _summand(seed, 7 + seed, fir=fir, shift=0.3 * seed - 1.0)
    m = gfs.algorithm.spectrum_minimum(H)
    ref, S = _pencil_minimum(H)
    scale = np.abs(S).max()
    assert m.value <= S.min() + 1e-12 * scale     # never above the samples
    assert m.value == pytest.approx(ref, abs=1e-9 * scale)
    assert gfs.algorithm.summand_spectrum(H, [m.theta])[0] == pytest.approx(
        m.value, abs=1e-12 * scale)
    # the lazily computed crossings are those at level 0
    _same_angles(m.crossings, gfs.algorithm.level_crossings(H, 0.0) if m.value <= 0
                 else np.zeros(0))


@pytest.mark.parametrize("fir", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_near_tangent_summand(seed, fir):
    # shift S so its minimum sits just above, then just below, the floor:
    # the exact test must tell them apart wherever the minimum lies
    H = _summand(10 + seed, 9, fir=fir)
    m = gfs.algorithm.spectrum_minimum(H)
    scale = np.abs(gfs.algorithm.summand_spectrum(H, DENSE)).max()
    A, B, C, D = pos._abcd(H)
    for sign in (1.0, -1.0):
        d = 1e-6 * scale * sign
        H2 = ct.ss(A, B, C, D + (d - m.value) / 2.0, dt=H.dt)
        m2 = gfs.algorithm.spectrum_minimum(H2)
        assert m2.value == pytest.approx(d, abs=1e-9 * scale)
        assert abs(m2.theta - m.theta) < 1e-4
        assert gfs.algorithm.is_positive_real(H2) == (sign > 0)
        ref, _ = _pencil_minimum(H2)
        assert m2.value == pytest.approx(ref, abs=1e-9 * scale)


@pytest.mark.parametrize("seed", range(8))
def test_reduction_agrees_with_full_pencil(seed):
    H = _summand(20 + seed, 4 + 2 * seed)
    A, B, C, D = pos._abcd(H)
    S = gfs.algorithm.summand_spectrum(H, DENSE)
    for level in np.r_[np.quantile(S, [0.1, 0.5, 0.9]), S.min() - 0.1]:
        R = 2.0 * D - level
        M = pos._symplectic(A, B, C, R)
        assert M is not None
        # every finite eigenvalue of the pencil is one of the 2n reduced ones
        n = A.shape[0]
        Z, I = np.zeros((n, n)), np.eye(n)
        zc, z1 = np.zeros((n, 1)), np.zeros((1, n))
        Mm = np.block([[A, Z, B], [Z, I, zc], [C, B.T, R]])
        Nm = np.block([[I, Z, zc], [Z, A.T, C.T], [z1, z1, np.zeros((1, 1))]])
        full = sla.eigvals(Mm, Nm)
        full = full[np.isfinite(full) & (np.abs(full) < 1e8)]
        red = np.linalg.eigvals(M)
        assert red.size == 2 * n and full.size == 2 * n
        dist = np.abs(full[:, None] - red[None, :]).min(axis=1)
        np.testing.assert_array_less(dist, 1e-7 * np.maximum(1, np.abs(full)))
        # and the unit-circle ones, the crossings, are the same
        _same_angles(pos._pencil_crossings(A, B, C, D, level),
                     pos._pencil_crossings(A, B, C, D, level, reduce=False))
        # each crossing is a point where S equals the level
        for t in pos._pencil_crossings(A, B, C, D, level):
            assert gfs.algorithm.summand_spectrum(H, [t])[0] == pytest.approx(
                level, abs=1e-8 * np.abs(S).max())


@pytest.mark.parametrize("seed", range(6))
def test_fir_chebyshev_crossings_agree_with_full_pencil(seed):
    n = [1, 3, 8, 20, 40, 126][seed]
    H = _summand(30 + seed, n, fir=True)
    A, B, C, D = pos._abcd(H)
    S = gfs.algorithm.summand_spectrum(H, np.linspace(0.0, np.pi, 4001))
    for level in np.r_[np.quantile(S, [0.05, 0.5, 0.95]), S.min() - 0.1]:
        _same_angles(gfs.algorithm.level_crossings(H, level),
                     pos._pencil_crossings(A, B, C, D, level, reduce=False))


def test_fir_grid_dip_and_proof():
    # S = 1 + 1.01 cos(40 theta) dips below 0 in 20 narrow intervals; raised
    # by 0.02 it is positive: both decided exactly, both agree with a grid
    c = np.zeros(41)
    c[0], c[40] = 1.0, 0.505
    H = gfs.algorithm.spectral_summand(gfs.fir(40), c)
    assert not gfs.algorithm.is_positive_real(H)
    assert gfs.algorithm.level_crossings(H).size == 40
    c[0] = 1.02
    H = gfs.algorithm.spectral_summand(gfs.fir(40), c)
    assert gfs.algorithm.is_positive_real(H)
    assert gfs.algorithm.spectrum_minimum(H).value == pytest.approx(0.01, abs=1e-12)


def test_crossings_are_copies_of_the_cache():
    H = gfs.algorithm.spectral_summand(gfs.fir(1), [0.0, 0.5])   # S = cos(theta)
    first = gfs.algorithm.level_crossings(H, 0.0)
    first[:] = -1.0
    np.testing.assert_allclose(gfs.algorithm.level_crossings(H, 0.0), [np.pi / 2])


def test_spectrum_minimum_needs_crossings_or_summand():
    with pytest.raises(ValueError, match="crossings=None and summand=None"):
        gfs.algorithm.SpectrumMinimum(0.0, 0.0)
