"""Half car in roll and bounce on a two-track road (issue 14, item 5)."""

import numpy as np
import pytest
import control as ct
import scipy.signal

import gfs_control as gfs

# road spectra fitted with the defaults: the free fit is kept where holding
# the level below the band costs in-band error, and says how much of its
# variance lies below the band (tests/test_band.py checks those warnings)
pytestmark = pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
)



def test_half_car_static_gains():
    car = gfs.vehicles.half_car(b=1.5)
    K = car.dcgain()                       # outputs x inputs
    out = car.output_labels
    # equal inputs: body lifts, no roll, no deflections
    same = K @ np.array([1.0, 1.0])
    assert np.allclose(same[[out.index("suspension_travel_L"),
                             out.index("tyre_deflection_R")]], 0, atol=1e-12)
    # the accelerations vanish at DC
    assert np.allclose(K[:2], 0, atol=1e-12)
    # antisymmetric: roll angle (z_rL - z_rR) / b, read from the states
    x = -np.linalg.solve(car.A, car.B @ np.array([1.0, -1.0]))
    assert np.isclose(x[car.state_labels.index("phi")], 2.0 / 1.5)
    with pytest.raises(ValueError, match="b must be a finite positive"):
        gfs.vehicles.half_car(b=0)


@pytest.fixture(scope="module")
def two_track():
    n = np.logspace(-2, 1, 63)
    Phi = gfs.road.two_track_spectrum(
        n, gfs.road.split_power_law,
        lambda n: gfs.road.isotropic_coherence(n, 1.5, 2.2))
    fit = gfs.fit_spectrum(n, Phi, order=10, cycles=True)
    single = gfs.fit_spectrum(n, gfs.road.split_power_law(n), order=6,
                              cycles=True)
    return n, Phi, fit, single


def test_lyapunov_rms_against_simulation(two_track):
    n, Phi, fit, single = two_track
    st = gfs.vehicles.half_car_study(fit, v=20.0, duration=120.0, seed=3)
    assert st.intensity == fit.noise_intensity == 0.5
    for name in ("bounce_acceleration", "roll_acceleration",
                 "suspension_travel_L"):
        i = st.output_labels.index(name)
        assert abs(st.rms_sim[i] / st.rms[i] - 1) < 0.08, name


def test_independent_tracks_overstate_roll(two_track):
    n, Phi, fit, single = two_track
    G1 = ct.ss(single.G_ss)
    independent = ct.append(G1, G1)
    coh = gfs.vehicles.half_car_study(fit, v=20.0)
    # a bare filter is taken as fitted per cycle/m, one-sided: the same
    same = gfs.vehicles.half_car_study(fit.G_ss, v=20.0)
    np.testing.assert_allclose(same.rms, coh.rms, rtol=1e-12)
    ind = gfs.vehicles.half_car_study(independent, v=20.0)
    # both road models have each track's PSD (within the fits' 1.1 dB)
    S = gfs.road.split_power_law(n)
    for G in (fit.G_ss, independent):
        Sh = gfs.algorithm.matrix_filter_spectrum(G, 2 * np.pi * n)
        for i in range(2):
            assert np.max(np.abs(10 * np.log10(Sh[:, i, i].real / S))) < 1.1
    # independence ignores the long-wavelength coherence: more roll (at
    # 20 m/s +14 % measured with this isotropic coherence, +49 % with the
    # rational one of the benchmark) and less bounce (-17 %)
    ratio = ind["roll_acceleration"] / coh["roll_acceleration"]
    assert ratio > 1.1
    assert ind["bounce_acceleration"] < 0.9 * coh["bounce_acceleration"]


def test_simulated_tracks_have_the_fitted_coherence(two_track):
    n, Phi, fit, single = two_track
    tr = gfs.vehicles.simulate_tracks(fit, 40000.0, 0.1, seed=5)
    # the same profiles as simulate_profile of the fit
    prof = gfs.simulate_profile(fit, 100.0, 0.1, seed=5)
    np.testing.assert_array_equal(prof.z, tr.z[:, :prof.x.size])
    f, C = scipy.signal.coherence(tr.z[0], tr.z[1], fs=10.0, nperseg=4096)
    f_, S = scipy.signal.welch(tr.z[0], fs=10.0, nperseg=4096)
    band = (f > 0.03) & (f < 1.0)
    fitted = fit.coherence(2 * np.pi * f[band])[:, 0, 1]
    # Welch's coherence estimate over K segments scatters by about
    # sqrt(2 C (1 - C)^2 / K) (Carter, Knapp & Nuttall 1973); 5 of those
    # where the coherence is not small.  Near C = 0 that approximation
    # fails: the estimate is biased up by about 1/K (its distribution is
    # then Beta(1, K - 1) for K independent segments), so there its mean
    # is checked
    k = (tr.z.shape[1] - 4096) // 2048 + 1
    sd = np.sqrt(2 * fitted * (1 - fitted) ** 2 / k)
    big = fitted > 0.05
    assert np.all(np.abs(C[band] - fitted)[big] < 5 * sd[big] + 0.02)
    small = fitted < 1e-3
    assert small.sum() > 10 and np.mean(C[band][small]) < 3.0 / k
    target = gfs.road.isotropic_coherence(f[band], 1.5, 2.2)
    assert np.mean(np.abs(C[band] - target)) < 0.05
    # the variance of each track in theory and in the samples
    assert np.allclose(np.var(tr.z, axis=1) / np.diag(tr.covariance), 1,
                       atol=0.25)
    with pytest.raises(ValueError, match="2 outputs"):
        gfs.vehicles.simulate_tracks(single.G_ss, 10.0, 0.1)
    with pytest.raises(ValueError, match="2 outputs"):
        gfs.vehicles.half_car_study(single, v=10.0)
    with pytest.raises(ValueError, match="contradicts the fit"):
        gfs.vehicles.half_car_study(fit, v=10.0, psd="two-sided")
