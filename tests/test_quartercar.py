"""Quarter-car model and ride study (gfs_control.vehicles.quartercar)."""

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from gfs_control import road

# IRI "Golden Car" per unit sprung mass (Sayers, Gillespie & Queiroz 1986,
# World Bank Technical Paper 45; Sayers 1995, TRR 1501; ASTM E1926)
K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15

# strictly proper spatial road filter: S(n) = |G(j 2 pi n)|^2, one-sided
G_ROAD = ct.tf([0.01], [1, 0.3]) * road.convergence_factor(3.0)


def _S(n):
    return gfs.filter_spectrum(G_ROAD, 2 * np.pi * n)


def test_quarter_car_is_golden_car():
    car = gfs.vehicles.quarter_car()
    A_ref = [[0, 1, 0, 0],
             [-K2, -C, K2, C],
             [0, 0, 0, 1],
             [K2 / MU, C / MU, -(K1 + K2) / MU, -C / MU]]
    np.testing.assert_allclose(car.A, A_ref, rtol=1e-14)
    np.testing.assert_allclose(car.B, [[0], [0], [0], [K1 / MU]], rtol=1e-14)
    np.testing.assert_allclose(car.C, [[-K2, -C, K2, C], [1, 0, -1, 0], [0, 0, 1, 0]],
                               rtol=1e-14)
    np.testing.assert_allclose(car.D, [[0], [0], [-1]])
    assert car.input_labels == ["z_r"]
    assert car.output_labels == ["body_acceleration", "suspension_travel",
                                 "tyre_deflection"]
    assert gfs.vehicles.GOLDEN_CAR == {"k_t": K1, "k_s": K2, "c_s": C, "m_u": MU}


def test_quarter_car_depends_only_on_ratios():
    m = 400.0
    car = gfs.vehicles.quarter_car(m_s=m, m_u=MU * m, k_s=K2 * m, c_s=C * m, k_t=K1 * m)
    ref = gfs.vehicles.quarter_car()
    for X, Y in zip((car.A, car.B, car.C, car.D), (ref.A, ref.B, ref.C, ref.D)):
        np.testing.assert_allclose(X, Y, rtol=1e-13)


def test_quarter_car_physics():
    car = gfs.vehicles.quarter_car()
    assert np.all(car.poles().real < 0)
    # a slow road lifts the whole car: no acceleration, travel or deflection
    np.testing.assert_allclose(np.real(car.dcgain()).ravel(), 0, atol=1e-12)
    # a fast road leaves the wheel behind: the tyre deflection is -z_r, and
    # the body feels it only through the damper, acc ~ (c_s/m_s)(k_t/m_u)/s
    # (relative degree 1: no feedthrough, finite RMS on a biproper road)
    s = 1j * 2 * np.pi * 1e4
    H = car(s)
    assert abs(H[2, 0] + 1) < 1e-4
    assert H[0, 0] == pytest.approx(C * K1 / MU / s, rel=1e-3)


@pytest.mark.parametrize("name", ["m_s", "m_u", "k_s", "c_s", "k_t"])
def test_quarter_car_parameters_validated(name):
    with pytest.raises(ValueError, match=f"{name} must be a finite positive number, "
                                         f"got {name}=0.0"):
        gfs.vehicles.quarter_car(**{name: 0.0})


@pytest.mark.parametrize("v", [10.0, 30.0])
def test_lyapunov_rms_matches_frequency_domain(v):
    st = gfs.ride_study(G_ROAD, v)
    assert st.response is None and st.rms_sim is None
    assert st.intensity == 0.5 and st.v == v
    # rms^2 = int_0^inf |H(j 2 pi f)|^2 S_f(f) df with S_f = S(f/v)/v (one-sided)
    f = np.logspace(-5, 4, 30001)
    _, Sf = road.spatial_to_temporal(f / v, _S(f / v), v)
    H = gfs.vehicles.quarter_car()(2j * np.pi * f)[:, 0, :]
    rms_ref = np.sqrt(np.trapezoid(np.abs(H) ** 2 * Sf, f, axis=-1))
    np.testing.assert_allclose(st.rms, rms_ref, rtol=1e-4)


def test_lyapunov_rms_matches_simulation():
    st = gfs.ride_study(G_ROAD, 20.0, duration=1000.0, dt=0.01, seed=1)
    assert isinstance(st.response, ct.TimeResponseData)
    assert st.response.outputs.shape == (3, 100001)
    assert np.all(np.isfinite(st.rms_sim_stderr))
    # within the statistical error of the record (batch means) and 5 %
    assert np.all(np.abs(st.rms_sim - st.rms) < 4 * st.rms_sim_stderr)
    np.testing.assert_allclose(st.rms_sim, st.rms, rtol=0.05)


def test_interconnection():
    st = gfs.ride_study(G_ROAD, 20.0)
    assert st.sys.input_labels == ["w"]
    labels = list(gfs.vehicles.quarter_car().output_labels)
    assert st.sys.output_labels == st.output_labels == labels
    assert st.sys.nstates == st.road.nstates + 4
    assert st.units == ("m/s^2", "m", "m")
    # the chain is road filter then car
    s = 2j * np.pi * np.array([0.3, 2.0, 11.0])
    Gt = road.spatial_to_temporal_filter(G_ROAD, 20.0)
    for sk in s:
        np.testing.assert_allclose(st.sys(sk)[:, 0],
                                   gfs.vehicles.quarter_car()(sk)[:, 0] * Gt(sk), rtol=1e-9)
    np.testing.assert_allclose(np.sqrt(np.diag(st.covariance)), st.rms)
    assert "body_acceleration=" in repr(st)


def test_biproper_road_gives_infinite_tyre_deflection():
    G = ct.tf([0.01, 0.003], [1, 0.3])  # D != 0, as fit.G usually is
    with pytest.warns(RuntimeWarning, match=r"\['tyre_deflection'\] have a direct "
                                            "feedthrough.*convergence_factor"):
        st = gfs.ride_study(G, 20.0, duration=50.0, dt=0.01, seed=0)
    assert st.rms[2] == np.inf and np.isnan(st.rms_sim[2])
    assert np.all(np.isfinite(st.rms[:2])) and np.all(np.isfinite(st.rms_sim[:2]))
    # the body acceleration is still finite and right: frequency domain again
    v = 20.0
    f = np.logspace(-5, 7, 60001)
    Sf = gfs.filter_spectrum(G, 2 * np.pi * f / v) / v
    H = gfs.vehicles.quarter_car()(2j * np.pi * f)[0, 0, :]
    assert st.rms[0] == pytest.approx(np.sqrt(np.trapezoid(np.abs(H) ** 2 * Sf, f)),
                                      rel=1e-3)


def test_two_sided_convention_doubles_mean_square():
    one = gfs.ride_study(G_ROAD, 20.0)
    two = gfs.ride_study(G_ROAD, 20.0, psd="two-sided")
    np.testing.assert_allclose(two.rms, np.sqrt(2) * one.rms, rtol=1e-12)


def test_ride_study_errors():
    with pytest.raises(ValueError, match="v must be a finite positive number, got v=0"):
        gfs.ride_study(G_ROAD, 0.0)
    with pytest.raises(ValueError, match="G_road must be SISO"):
        gfs.ride_study(ct.rss(2, 2, 1, strictly_proper=True), 10.0)
    with pytest.raises(ValueError, match="G_road must be stable"):
        gfs.ride_study(ct.tf([1], [1, 0]), 10.0)
    car2 = ct.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="car must have one input"):
        gfs.ride_study(G_ROAD, 10.0, car=car2)
    with pytest.raises(ValueError, match="duration must be a finite positive number"):
        gfs.ride_study(G_ROAD, 10.0, duration=-1.0)


# ------------------------------------------------------- issue 10, items 7-8
@pytest.mark.parametrize("args, kwargs, match", [
    ((5, 10.0), {}, r"G_road must be a control.TransferFunction or control.StateSpace"),
    ((ct.tf([np.nan], [1, 1, 1]), 10.0), {}, r"G_road must have finite coefficients"),
    ((G_ROAD, 1e-300), {}, r"the ride model \(G_road at v=1e-300 m/s, then car\) "
                           r"has poles too close .* check v \(m/s\)"),
    ((G_ROAD, 1e300), {}, r"the ride model \(G_road at v=1e\+300 m/s"),
    ((G_ROAD, np.nan), {}, r"v must be a finite positive number, got v=nan"),
    ((G_ROAD, "fast"), {}, r"v must be a finite positive number, got v='fast'"),
    ((G_ROAD, 10.0), dict(duration=1e12),
     r"duration=1e\+12 with dt=.* would give .*e\+14 samples .* max_samples"),
    ((G_ROAD, 10.0), dict(duration=1.0, dt=1e-300), r"would give 1e\+300 samples"),
    ((G_ROAD, 10.0), dict(duration=1.0, dt=2.0),
     r"duration must be at least one dt, got duration=1.0 and dt=2.0"),
    ((G_ROAD, 10.0), dict(duration=1.0, dt=-1.0), r"dt must be a finite positive"),
    ((G_ROAD, 10.0), dict(duration=10.0, max_samples=100), r"max_samples=100"),
    ((G_ROAD, 10.0), dict(duration=10.0, seed="x"), r"seed must be None"),
    ((G_ROAD, 10.0), dict(car=ct.tf([1], [1, 0, 1])), r"car must be stable"),
    ((G_ROAD, 10.0), dict(car=ct.tf([np.inf], [1, 1])), r"car must have finite"),
    ((G_ROAD, 10.0), dict(car=ct.tf([1], [1, 0.5], True)),
     r"car must be a continuous-time system"),
    ((G_ROAD, 10.0), dict(car="golden"), r"car must be a control.TransferFunction"),
])
def test_ride_study_arguments_named(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gfs.ride_study(*args, **kwargs)


def test_rms_scales_as_sqrt_v_down_to_the_checked_range():
    # G = 1/(s+1) in space: at low speed the road is white over the car's
    # band (temporal PSD ~ v / (2 pi f)^2), so each RMS is proportional to
    # sqrt(v); the covariance keeps that to 1e-5 where the check lets it run
    G = ct.tf([1], [1, 1])
    ref = gfs.ride_study(G, 1e-4).rms / np.sqrt(1e-4)
    for v in (1e-6, 1e-8):   # slowest pole 1.5e-10 of the car's fastest at 1e-8
        np.testing.assert_allclose(gfs.ride_study(G, v).rms / np.sqrt(v), ref,
                                   rtol=1e-5)
    with pytest.raises(ValueError, match="ratio 1.48e-11 < 1e-10"):
        gfs.ride_study(G, 1e-9)
