"""p x p fits as trustworthy as p = 1 (issue 24): exact recovery with a
singular Phi(inf), samples singular at one frequency, fit.G at the
normalized scale.

All cases use ``w = np.logspace(-2, 2, 160)``.  The error measured is the
one of :meth:`MatrixSpectrumFit.relative_error`: the max over the samples of
``||Phi_hat - Phi||_F / ||Phi||_F``.
"""

import numpy as np
import control as ct
import pytest

import gfs_control as gfs
from gfs_control import fit_matrix_spectrum
from gfs_control.pipeline.response import _transmission_zeros

W = np.logspace(-2, 2, 160)

# McMillan degree 3 (G1_12 = 0.5 (s + 0.4)/(s + 0.4) = 0.5), G1(inf) =
# [[0, 0.5], [0, 1]]: Phi(inf) has rank 1 and neither channel is strictly
# proper; (row 0 - row 0.5 * row 1) is, with relative degree 1.
G1 = ct.tf([[[2.0], [0.5, 0.2]], [[0.0], [1, 0.8, 5]]],
           [[[1, 1.5], [1, 0.4]], [[1], [1, 1, 9]]])
# first-order entries, McMillan degree 4, D = 0
G4 = ct.tf([[[1, 2], [0.5]], [[0.3], [2, 1]]],
           [[[1, 1], [1, 3]], [[1, 0.5], [1, 4]]])


def _check_filter(fit):
    """Stable, every transmission zero in the open LHP, G and G_ss agree."""
    G = fit.G_ss
    assert np.all(np.linalg.eigvals(G.A).real < 0)
    assert np.all(_transmission_zeros(G).real < 0)
    for s in (0.0, 1j * fit.omega[len(fit.omega) // 2], 1j * fit.omega[-1]):
        a, b = np.asarray(fit.G(s)), np.asarray(G(s))
        assert np.all(np.isfinite(a))
        row = np.linalg.norm(b, axis=1, keepdims=True)
        assert np.all(np.abs(a - b) <= 1e-6 * row)
    for i in range(G.noutputs):
        for j in range(G.ninputs):
            den = np.atleast_1d(np.asarray(fit.G.den[i][j], dtype=float))
            assert np.all(np.abs(np.roots(den)) > 1e-3 * fit.omega[1])


def test_mcmillan_degree_of_G1():
    assert ct.minreal(ct.ss(G1), verbose=False).nstates == 3
    D = np.asarray(ct.ss(G1).D)
    assert np.linalg.matrix_rank(D @ D.T) == 1


@pytest.fixture(scope="module")
def phi1():
    P = gfs.algorithm.matrix_filter_spectrum(ct.ss(G1), W)
    F = np.asarray(ct.ss(G1)(1j * W[7]))      # Phi_ij = sum_k G_ik conj(G_jk)
    assert np.allclose(P[7], F @ F.conj().T)
    return P


def test_singular_phi_inf_exact_at_mcmillan_degree(phi1):
    fit = fit_matrix_spectrum(W, phi1, order=3)
    assert fit.G_ss.nstates == 3
    assert fit.relative_error() <= 1e-6
    assert not np.allclose(fit.rotation, np.diag(np.diag(fit.rotation)))
    assert any("singular" in n for n in fit.notes)
    _check_filter(fit)
    # the summand spectrum is mapped back through the rotation too
    assert np.max(np.abs(fit.summand_spectrum() - phi1)) < 1e-5


def test_singular_phi_inf_automatic_order(phi1):
    fit = gfs.fit_spectrum(W, phi1)
    assert fit.G_ss.nstates <= 3
    assert fit.relative_error() <= 1e-6
    _check_filter(fit)


@pytest.mark.parametrize("kind", ["diag(a, 0)", "zero"])
def test_sample_singular_at_one_frequency(kind):
    Phi = gfs.algorithm.matrix_filter_spectrum(ct.ss(G4), W)
    P = Phi.copy()
    P[80] = np.diag([P[80, 0, 0].real, 0.0]) if kind != "zero" else 0.0
    fit = fit_matrix_spectrum(W, P, order=4)
    assert fit.G_ss.nstates == 4
    keep = np.arange(W.size) != 80
    err = (np.linalg.norm(fit.spectrum()[keep] - Phi[keep], axis=(1, 2))
           / np.linalg.norm(Phi[keep], axis=(1, 2)))
    assert err.max() < 1e-6
    # the sample carried no weight: the fit passes through the truth there
    assert np.linalg.norm(fit.spectrum()[80] - Phi[80]) < (
        1e-6 * np.linalg.norm(Phi[80]))
    assert any("no weight" in n for n in fit.notes)
    assert np.isfinite(fit.relative_error())
    _check_filter(fit)


def test_all_zero_sample_allowed_but_indefinite_refused():
    Phi = gfs.algorithm.matrix_filter_spectrum(ct.ss(G4), W)
    P = Phi.copy()
    P[3] = np.array([[1.0, 2.0], [2.0, 1.0]]) * Phi[3, 0, 0].real
    with pytest.raises(ValueError, match="positive semidefinite"):
        fit_matrix_spectrum(W, P, order=4)


@pytest.mark.parametrize("w_scale, ch_scale", [(1e-6, 1.0), (1.0, 1e-20),
                                               (1e6, 1e20)])
def test_G_at_normalized_scale(w_scale, ch_scale):
    Phi = gfs.algorithm.matrix_filter_spectrum(ct.ss(G4), W)
    k = np.array([1.0, ch_scale])
    fit = fit_matrix_spectrum(W * w_scale, Phi * k[:, None] * k[None, :],
                              order=4)
    assert fit.G_ss.nstates == 4
    assert fit.relative_error() < 1e-6
    G0 = np.asarray(fit.G(0))
    assert np.all(np.isfinite(G0))
    _check_filter(fit)
