"""The Riccati solvers of ``pipeline._riccati``: doubling for several inputs.

Equations with several inputs are solved first by structure-preserving
doubling (the DARE directly, the CARE through its Cayley transform); the
solutions are checked here against scipy's Schur solvers, for the equation
residual and for the stabilizing property, and a doubling that cannot
converge falls back to SLICOT.
"""

import numpy as np
import pytest
import scipy.linalg as sla

from gfs_control.pipeline import _riccati


def _stable(rng, n, radius):
    A = rng.standard_normal((n, n))
    return A * (radius / np.max(np.abs(np.linalg.eigvals(A))))


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("n, m", [(6, 2), (40, 2), (30, 3)])
def test_dare_with_several_inputs_recovers_a_known_factor(seed, n, m):
    # the summand (A, F, C, E/2) of a known stable, minimum-phase factor
    # G0 = (A, B0, C, I): F = A P C^T + B0, E = C P C^T + I with
    # P = A P A^T + B0 B0^T.  The factor's equation (30),
    # dare(A^T, C^T, 0, E, S=F), has the stabilizing solution X = -P.
    # Poles at radius 0.97, as near the circle as the fits' summands.
    rng = np.random.default_rng(seed)
    A = _stable(rng, n, 0.97)
    C = rng.standard_normal((m, n)) / np.sqrt(n)
    B0 = 0.2 * rng.standard_normal((n, m)) / np.sqrt(n)
    while np.max(np.abs(np.linalg.eigvals(A - B0 @ C))) >= 0.99:
        B0 = B0 / 2          # minimum phase: zeros inside the circle
    P = sla.solve_discrete_lyapunov(A, B0 @ B0.T)
    F, E = A @ P @ C.T + B0, C @ P @ C.T + np.eye(m)
    args = (A.T, C.T, np.zeros((n, n)), E, F)
    X = _riccati._dare_doubling(*args)
    assert X is not None
    np.testing.assert_allclose(X, -P, rtol=0, atol=1e-9 * np.abs(P).max())
    Y = sla.solve_discrete_are(*args[:4], s=F)
    np.testing.assert_allclose(X, Y, rtol=0, atol=1e-9 * np.abs(P).max())
    assert np.allclose(_riccati.dare(*args), X, rtol=0,
                       atol=1e-12 * np.abs(P).max())


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("n, m", [(6, 2), (40, 2)])
def test_care_with_several_inputs_matches_scipy(seed, n, m):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n) - 1.5 * np.eye(n)
    B = rng.standard_normal((n, m))
    Q = rng.standard_normal((n, n))
    Q = Q @ Q.T
    R = np.eye(m) + 0.1 * np.diag(np.arange(m))
    X = _riccati._care_doubling(A, B, Q, R)
    assert X is not None
    Y = sla.solve_continuous_are(A, B, Q, R)
    np.testing.assert_allclose(X, Y, rtol=0, atol=1e-8 * np.abs(Y).max())
    X2 = _riccati.care(A, B, Q, R)
    assert np.max(np.linalg.eigvals(A - B @ np.linalg.solve(R, B.T @ X2))
                  .real) < 0.0


def test_no_stabilizing_solution_falls_back():
    # A with an eigenvalue on the unit circle that B cannot reach: no
    # stabilizing solution; doubling returns None and dare reports None
    # (neither SLICOT nor scipy finds one)
    A = np.diag([1.0, 0.5])
    B = np.array([[0.0, 0.0], [1.0, 0.0]])
    Q, R, S = np.eye(2), np.eye(2), np.zeros((2, 2))
    assert _riccati._dare_doubling(A, B, Q, R, S) is None
    X = _riccati.dare(A, B, Q, R, S)
    if X is not None:   # a solver's answer must then be stabilizing
        K = np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T)
        assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0
