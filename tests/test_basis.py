"""Orthonormal bases (21)-(23): orthonormality, evaluation, special cases."""

import numpy as np
import pytest

import gfs_control as gfs

BASES = {
    "fir": lambda: gfs.fir(12),
    "laguerre": lambda: gfs.laguerre(0.8, 10),
    "laguerre_neg": lambda: gfs.laguerre(-0.6, 5),
    "kautz": lambda: gfs.kautz(0.7 * np.exp(0.9j), 8),
    "tm": lambda: gfs.takenaka_malmquist(
        [0.9, 0.3 - 0.85j, -0.5, 0.3 + 0.85j, 0.0, 0.95j, -0.95j, 0.9]),
}
THETA = np.linspace(0, 2 * np.pi, 8192, endpoint=False)


def _tm_complex(poles, z):
    """Complex Takenaka-Malmquist functions, eq. (21) in forward-shift form."""
    out, blaschke = [], np.ones_like(z)
    for p in poles:
        out.append(np.sqrt(1 - abs(p) ** 2) / (z - p) * blaschke)
        blaschke = blaschke * (1 - np.conj(p) * z) / (z - p)
    return np.array(out)


@pytest.fixture(params=sorted(BASES))
def basis(request):
    return BASES[request.param]()


def test_gram_matrix_is_identity(basis):
    F = basis.freqresp(THETA)
    gram = F @ F.conj().T / THETA.size  # exact quadrature for these poles
    np.testing.assert_allclose(gram, np.eye(len(basis)), atol=1e-10)


def test_realization_is_input_normal(basis):
    A, B = basis.ss.A, basis.ss.B
    np.testing.assert_allclose(A @ A.T + B @ B.T, np.eye(len(basis)), atol=1e-13)
    assert basis.ss.dt is True and basis.ss.ninputs == 1
    assert basis.ss.noutputs == len(basis)


def test_vectorized_evaluation_matches_python_control(basis):
    th = np.linspace(0, np.pi, 37)
    ref = basis.ss(np.exp(1j * th))[:, 0, :]
    np.testing.assert_allclose(basis.freqresp(th), ref, atol=1e-12, rtol=0)


def test_impulse_responses_are_real(basis):
    F = basis.freqresp(THETA)
    h = np.fft.ifft(F, axis=1)  # coefficients of z^-k on the circle
    assert np.abs(h.imag).max() < 1e-12
    # and they are the Markov parameters C A^(k-1) B of the real realization
    A, B = basis.ss.A, basis.ss.B
    np.testing.assert_allclose(h[:, 1].real, B[:, 0], atol=1e-12)
    np.testing.assert_allclose(h[:, 2].real, (A @ B)[:, 0], atol=1e-12)


def test_spans_the_takenaka_malmquist_functions(basis):
    # The complex functions of (21) with the same poles lie in the real span.
    F = basis.freqresp(THETA)
    T = _tm_complex(basis.poles, np.exp(1j * THETA))
    coef = T @ F.conj().T / THETA.size
    np.testing.assert_allclose(coef @ F, T, atol=1e-9)


def test_fir_is_the_delay_basis():
    th = np.linspace(0, np.pi, 9)
    k = np.arange(1, 7)[:, None]
    np.testing.assert_allclose(gfs.fir(6).freqresp(th), np.exp(-1j * k * th),
                               atol=1e-15)
    np.testing.assert_allclose(gfs.laguerre(0.0, 6).freqresp(th),
                               gfs.fir(6).freqresp(th), atol=1e-15)


def test_laguerre_closed_form():
    a, th = 0.6, np.linspace(0, np.pi, 11)
    z = np.exp(1j * th)
    k = np.arange(1, 6)[:, None]
    ref = np.sqrt(1 - a**2) / (z - a) * ((1 - a * z) / (z - a)) ** (k - 1)
    np.testing.assert_allclose(gfs.laguerre(a, 5).freqresp(th), ref, atol=1e-13)


def test_kautz_poles_and_pairs():
    p = 0.5 - 0.6j
    b = gfs.kautz(p, 6)
    ev = np.linalg.eigvals(b.ss.A)  # defective (repeated pair): ~1e-5 accurate
    assert np.all(np.minimum(abs(ev - p), abs(ev - np.conj(p))) < 1e-4)
    assert b.poles[0].imag > 0


def test_tm_pairs_conjugates_in_any_order():
    b = gfs.takenaka_malmquist([0.2 - 0.3j, 0.5, 0.2 + 0.3j])
    np.testing.assert_allclose(b.poles, [0.2 + 0.3j, 0.2 - 0.3j, 0.5])


@pytest.mark.parametrize("call, match", [
    (lambda: gfs.fir(0), r"M must be a positive integer .* got M=0"),
    (lambda: gfs.fir(2.5), r"M must be a positive integer, got M=2.5"),
    (lambda: gfs.laguerre(1.0, 3), r"pole must lie strictly inside the unit circle"),
    (lambda: gfs.laguerre(0.5j, 3), r"pole of a Laguerre basis must be real"),
    (lambda: gfs.kautz(0.5, 4), r"pole of a Kautz basis must be complex"),
    (lambda: gfs.kautz(0.5j, 3), r"M of a Kautz basis must be even, got M=3"),
    (lambda: gfs.takenaka_malmquist([]), r"poles must be a non-empty"),
    (lambda: gfs.takenaka_malmquist([0.5, 1.2]), r"poles\[1\] must lie strictly inside"),
    (lambda: gfs.takenaka_malmquist([0.5 + 0.1j]), r"poles\[0\]=.* has no conjugate"),
])
def test_bad_basis_arguments(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.mark.parametrize("poles, match", [
    ([1.5], r"poles\[0\] must lie strictly inside the unit circle.*1\.5"),
    ([0.5, -1.0], r"poles\[1\] must lie strictly inside"),
    ([np.nan], r"poles\[0\] must lie strictly inside .*nan"),
    ([0.1, np.inf], r"poles\[1\] must lie strictly inside .*inf"),
    ([0.5j], r"poles\[0\]=0\.5j must be followed by its conjugate, got nothing"),
    ([0.5j, 0.1], r"poles\[0\]=0\.5j must be followed by its conjugate, got"),
    ([0.2 + 0.3j, 0.5, 0.2 - 0.3j], r"poles\[0\]=.* must be followed by its conj"),
    ([[0.5]], r"poles must be a non-empty 1-D array, got shape \(1, 1\)"),
    ([], r"poles must be a non-empty 1-D array, got shape \(0,\)"),
    (0.5, r"poles must be a non-empty 1-D array, got shape \(\)"),
    (["a"], r"poles must be an array of complex numbers"),
])
def test_constructor_rejects_bad_poles(poles, match):
    with pytest.raises(ValueError, match=match):
        gfs.algorithm.OrthonormalBasis(poles)


def test_constructor_kind_and_pair_order():
    with pytest.raises(ValueError, match=r"kind must be one of .* got kind='gobf'"):
        gfs.algorithm.OrthonormalBasis([0.5], kind="gobf")
    # a pair given negative imaginary part first is stored positive first and
    # spans the same functions as the one built by takenaka_malmquist
    b = gfs.algorithm.OrthonormalBasis([0.2 - 0.3j, 0.2 + 0.3j])
    np.testing.assert_array_equal(b.poles, [0.2 + 0.3j, 0.2 - 0.3j])
    ref = gfs.takenaka_malmquist([0.2 + 0.3j, 0.2 - 0.3j])
    th = np.linspace(0, np.pi, 7)
    np.testing.assert_allclose(b.freqresp(th), ref.freqresp(th), rtol=1e-13)
