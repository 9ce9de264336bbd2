"""Half car in roll and bounce on a two-track road, and two-track profiles.

The roll-plane half car: a sprung body (mass m_s, roll inertia I_x) on two
suspensions (k_s, c_s) at ``y = +-b/2`` over two unsprung masses m_u on
tyres k_t, driven by the left and right road heights.  With the body
heights at the suspensions ``z_L = z + (b/2) phi``, ``z_R = z - (b/2) phi``
and the suspension forces ``F_i = k_s (z_ui - z_i) + c_s (v_ui - v_i)``::

    m_s  z''   = F_L + F_R
    I_x  phi'' = (b/2) (F_L - F_R)
    m_u  z_ui'' = -F_i + k_t (z_ri - z_ui)

Per wheel the defaults are the IRI Golden Car of
:func:`gfs_control.vehicles.quarter_car` (ratios to the sprung mass of one wheel,
250 kg); the roll inertia ``I_x = m_s rho^2`` with radius of gyration
``rho = 0.5 m`` and the track ``b = 1.5 m`` are assumptions of this model
(typical passenger-car values), not taken from a standard.

:func:`half_car_study` drives it with a p = 2 road filter (from
:func:`gfs_control.fit_matrix_spectrum` on
:func:`gfs_control.families.road.two_track_spectrum`) through ``control.interconnect``
and gives RMS responses from the Lyapunov equation and from an exact
sampled simulation; :func:`simulate_tracks` gives left and right profiles
from the one 2 x 2 filter.
"""

import numpy as np
import control as ct

from ..families.road import spatial_to_temporal_filter, _positive
from ..noise import _output_covariance
from ..simulate import (_filter_and_intensity, simulate_profile,
                       white_noise_response)

__all__ = ["half_car", "HalfCarStudy", "half_car_study", "TrackProfiles",
           "simulate_tracks"]

_OUTPUTS = ("bounce_acceleration", "roll_acceleration", "suspension_travel_L",
            "suspension_travel_R", "tyre_deflection_L", "tyre_deflection_R")


def half_car(m_s=500.0, I_x=500.0 * 0.5 ** 2, b=1.5, m_u=0.15 * 250.0,
             k_s=63.3 * 250.0, c_s=6.0 * 250.0, k_t=653.0 * 250.0):
    """Linear roll-plane half car with left and right road inputs.

    Parameters
    ----------
    m_s : float
        Sprung mass, kg (two Golden-Car wheels of 250 kg).
    I_x : float
        Roll inertia of the body, kg m^2 (default ``m_s * 0.5^2``).
    b : float
        Track width, m.
    m_u, k_s, c_s, k_t : float
        Per wheel: unsprung mass (kg), suspension stiffness (N/m) and
        damping (N s/m), tyre stiffness (N/m); Golden Car ratios
        (:data:`gfs_control.vehicles.GOLDEN_CAR`) times 250 kg.

    Returns
    -------
    car : control.StateSpace
        Inputs ``'z_rL', 'z_rR'`` (m); outputs ``'bounce_acceleration'``
        (m/s^2), ``'roll_acceleration'`` (rad/s^2), the two suspension
        travels and the two tyre deflections (m).

    Examples
    --------
    >>> car = gfs.vehicles.half_car()
    >>> car.input_labels, car.nstates
    (['z_rL', 'z_rR'], 8)
    >>> bool(np.all(car.poles().real < 0))
    True
    """
    m_s, I_x, b, m_u, k_s, c_s, k_t = (_positive(name, x) for name, x in (
        ("m_s", m_s), ("I_x", I_x), ("b", b), ("m_u", m_u), ("k_s", k_s),
        ("c_s", c_s), ("k_t", k_t)))
    h = b / 2.0
    # q = [z, phi, z_uL, z_uR]; suspension deflections e_i = z_ui - z_i
    T = np.array([[-1.0, -h, 1.0, 0.0], [-1.0, h, 0.0, 1.0]])  # e = T q
    K = k_s * T.T @ T    # generalized forces -K q - Cd q' from F_i = k_s e_i
    Cd = c_s * T.T @ T
    Kt = np.diag([0.0, 0.0, k_t, k_t])
    Mm = np.diag([m_s, I_x, m_u, m_u])
    Mi = np.linalg.inv(Mm)
    Bq = np.zeros((4, 2))
    Bq[2, 0] = Bq[3, 1] = k_t
    A = np.block([[np.zeros((4, 4)), np.eye(4)],
                  [-Mi @ (K + Kt), -Mi @ Cd]])
    B = np.vstack([np.zeros((4, 2)), Mi @ Bq])
    C = np.vstack([A[4:6],                                  # z'', phi''
                   np.hstack([-T, np.zeros((2, 4))]),       # z_i - z_ui
                   np.hstack([np.zeros((2, 2)), np.eye(2), np.zeros((2, 4))])])
    D = np.vstack([B[4:6], np.zeros((2, 2)), -np.eye(2)])
    return ct.ss(A, B, C, D, inputs=["z_rL", "z_rR"], outputs=list(_OUTPUTS),
                 states=["z", "phi", "z_uL", "z_uR", "v", "omega_x", "v_uL",
                         "v_uR"], name="half_car")


class HalfCarStudy:
    """Result of :func:`half_car_study`.

    Attributes
    ----------
    rms : ndarray
        RMS of each output from the Lyapunov equation (inf with a
        feedthrough of the white noise).
    rms_sim : ndarray or None
        RMS of the simulated outputs (NaN where `rms` is inf).
    output_labels : list of str
    covariance : ndarray
        Output covariance.
    sys : control.StateSpace
        The interconnection: inputs ``'w[0]', 'w[1]'`` (independent white
        noises of intensity `intensity`), outputs of the car.
    road : control.StateSpace
        The temporal 2 x 2 road filter.
    v, intensity : float

    Examples
    --------
    >>> G = ct.ss(-0.3 * np.eye(2), np.eye(2), 0.01 * np.eye(2), np.zeros((2, 2)))
    >>> st = gfs.vehicles.half_car_study(G, v=10.0)
    >>> isinstance(st, gfs.vehicles.HalfCarStudy), st.rms.shape
    (True, (6,))
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __getitem__(self, name):
        """RMS of the output `name` (Lyapunov)."""
        return float(self.rms[self.output_labels.index(name)])

    def __repr__(self):
        parts = ", ".join(f"{k}={r:.4g}" for k, r in zip(self.output_labels,
                                                          self.rms))
        return f"<HalfCarStudy v={self.v:g} m/s, rms: {parts}>"


def _two_track_filter(G, psd, name):
    """``(state space, intensity, psd)`` of a two-track fit or filter."""
    from ..result import SpectrumFit

    sys = G.G_ss if isinstance(G, SpectrumFit) else G
    try:
        sys = ct.ss(sys)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be a fit of a two-track spectrum or a python-control "
            f"system, got {type(G).__name__}") from None
    if sys.noutputs != 2 or not ct.isctime(sys, strict=True):
        raise ValueError(
            f"{name} must be a continuous-time filter with 2 outputs (left, "
            f"right track), got {sys.noutputs} outputs and dt={sys.dt}")
    return _filter_and_intensity(G, psd, name, siso=False)


def half_car_study(G_road, v, car=None, *, psd=None, duration=None,
                   dt=None, seed=None):
    """RMS responses of a half car on a two-track road given by a 2 x m filter.

    The spatial filter (s in rad/m, ``G G^H = Phi`` of
    :func:`gfs_control.families.road.two_track_spectrum`) becomes the temporal one
    ``G(s/v)/sqrt(v)`` and is connected to the car with
    ``control.interconnect``.  Pass the fit itself, as to
    :func:`gfs_control.ride_study`: its m white-noise inputs then have the
    intensity ``fit.noise_intensity`` (1/2 for a one-sided density per
    cycle/m, ``gfs.fit_spectrum(n, Phi, cycles=True)``); a bare filter is
    taken as fitted per cycle/m in the convention `psd`.  Two independent
    tracks are the filter ``diag(G_1, G_1)`` of one track's SISO fit.

    Parameters
    ----------
    G_road : SpectrumFit, control.StateSpace or control.TransferFunction
        A p = 2 fit of the two tracks, or a stable filter with 2 outputs
        (left, right).
    v : float
        Speed, m/s.
    car : control.StateSpace, optional
        Default :func:`half_car`.
    psd : {None, 'one-sided', 'two-sided'}
        Convention of the spectrum a bare filter was fitted to (per
        cycle/m); default one-sided.  None for a fit, which knows its own.
    duration, dt, seed
        Optional exact sampled simulation (as :func:`gfs_control.ride_study`).

    Returns
    -------
    HalfCarStudy

    Examples
    --------
    >>> G = ct.ss(-0.3 * np.eye(2), np.eye(2), 0.01 * np.eye(2), np.zeros((2, 2)))
    >>> st = gfs.vehicles.half_car_study(G, v=20.0)
    >>> bool(st["roll_acceleration"] > 0 and st["bounce_acceleration"] > 0)
    True
    """
    v = _positive("v", v)
    G, q, psd = _two_track_filter(G_road, psd, "G_road")
    Gt = spatial_to_temporal_filter(G, v)
    m = Gt.ninputs
    road = ct.ss(Gt.A, Gt.B, Gt.C, Gt.D, inputs=[f"w[{i}]" for i in range(m)],
                 outputs=["z_rL", "z_rR"], name="road",
                 states=[f"road_x{i}" for i in range(Gt.nstates)])
    car = half_car() if car is None else ct.ss(car)
    outputs = list(car.output_labels)
    vehicle = ct.ss(car.A, car.B, car.C, car.D, inputs=["z_rL", "z_rR"],
                    outputs=outputs, states=list(car.state_labels), name="car")
    sys = ct.interconnect(
        [road, vehicle], connections=[["car.z_rL", "road.z_rL"],
                                      ["car.z_rR", "road.z_rR"]],
        inplist=[f"road.w[{i}]" for i in range(m)],
        inputs=[f"w[{i}]" for i in range(m)],
        outlist=[f"car.{y}" for y in outputs], outputs=outputs, name="ride")
    cov, _, feed = _output_covariance(sys, q)
    rms = np.sqrt(np.diag(cov))
    rms_sim = None
    if duration is not None:
        duration = _positive("duration", duration)
        if dt is None:
            dt = 0.25 / np.max(np.abs(np.linalg.eigvals(sys.A)))
        dt = _positive("dt", dt)
        t = np.arange(0.0, duration + dt / 2, dt)
        keep = np.flatnonzero(~feed)
        C = np.atleast_2d(np.asarray(sys.C, dtype=float))
        sub = ct.ss(sys.A, sys.B, C[keep], np.zeros((keep.size, m)))
        y = white_noise_response(sub, t, intensity=q, seed=seed).outputs
        rms_sim = np.full(len(outputs), np.nan)
        rms_sim[keep] = np.sqrt(np.mean(y ** 2, axis=1))
    return HalfCarStudy(rms=rms, rms_sim=rms_sim, output_labels=outputs,
                        covariance=cov, sys=sys, road=road, v=v, intensity=q)


class TrackProfiles:
    """Left and right road profiles from one 2 x m filter (:func:`simulate_tracks`).

    Attributes
    ----------
    x : ndarray
        Positions, m.
    z : ndarray, shape (2, N)
        Left (row 0) and right (row 1) heights, m.
    spacing : float
    G : control.StateSpace
    intensity : float
    covariance : ndarray, shape (2, 2)
        Covariance of the two heights in theory.

    Examples
    --------
    >>> G = ct.ss(-0.3 * np.eye(2), np.eye(2), 0.01 * np.eye(2), np.zeros((2, 2)))
    >>> tr = gfs.vehicles.simulate_tracks(G, 100.0, 0.5, seed=0)
    >>> tr.z.shape
    (2, 201)
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self):
        return (f"<TrackProfiles {self.x.size} samples, spacing="
                f"{self.spacing:g} m>")


def simulate_tracks(G, length, spacing, *, psd=None, seed=None):
    """Left and right profiles of a two-track road from one filter.

    :func:`gfs_control.simulate_profile` of a two-track fit (the fit of
    :func:`gfs_control.families.road.two_track_spectrum`, driven with
    ``fit.noise_intensity``) or of a 2 x m spatial filter (``G G^H = Phi``
    per cycle/m, driven by m independent white noises of intensity 1/2 for
    a one-sided PSD), sampled exactly; the two profiles have the
    auto-spectra and the coherence of Phi.

    Parameters
    ----------
    G : SpectrumFit or control.StateSpace
        A p = 2 fit, or a stable, strictly proper filter with 2 outputs.
    length, spacing : float
        m.
    psd : {None, 'one-sided', 'two-sided'}
        As :func:`simulate_profile`: for a bare filter (default one-sided);
        None for a fit.
    seed : None, int or numpy.random.Generator

    Returns
    -------
    TrackProfiles

    Examples
    --------
    >>> G = ct.ss(-0.3 * np.eye(2), [[1.0, 0.0], [0.9, 0.4]], 0.01 * np.eye(2),
    ...           np.zeros((2, 2)))
    >>> tr = gfs.vehicles.simulate_tracks(G, 10000.0, 0.5, seed=1)
    >>> r = np.corrcoef(tr.z)[0, 1]
    >>> bool(abs(r - 0.9 / np.sqrt(0.97)) < 0.05)
    True
    """
    _two_track_filter(G, psd, "G")
    prof = simulate_profile(G, length, spacing, psd=psd, seed=seed)
    return TrackProfiles(x=prof.x, z=prof.z, spacing=prof.spacing, G=prof.G,
                         intensity=prof.intensity, covariance=prof.covariance)
