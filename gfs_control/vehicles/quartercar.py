"""Quarter-car model and a ride study on a random road (the paper's ref. [19]).

The 2-DOF quarter car: sprung mass m_s on a spring k_s and damper c_s over
the unsprung mass m_u, which rides on the tyre spring k_t over the road
height z_r (tyre damping neglected).  With the states
``[z_s, v_s, z_u, v_u]`` (absolute heights and velocities, m and m/s)::

    m_s dv_s/dt = -k_s (z_s - z_u) - c_s (v_s - v_u)
    m_u dv_u/dt =  k_s (z_s - z_u) + c_s (v_s - v_u) - k_t (z_u - z_r)

The default parameters are the "Golden Car" of the International Roughness
Index, per unit sprung mass ``k_t/m_s = 653 s^-2``, ``k_s/m_s = 63.3 s^-2``,
``c_s/m_s = 6.0 s^-1``, ``m_u/m_s = 0.15`` (Sayers, Gillespie & Queiroz,
"The International Road Roughness Experiment", World Bank Technical Paper
45, 1986; M. W. Sayers, "On the calculation of International Roughness
Index from longitudinal road profile", Transp. Res. Rec. 1501:1-12, 1995;
ASTM E1926), scaled to ``m_s = 250`` kg.  The outputs depend only on these
ratios.

:func:`ride_study` drives the car with a spatial road filter G (fitted to a
one-sided PSD in m^2/(cycle/m), see :mod:`gfs_control.families.road`) at speed v:
``G_t(s) = G(s / v) / sqrt(v)`` driven by white noise of intensity 1/2
(:func:`gfs_control.families.road.spatial_to_temporal_filter`), connected to the car
with ``control.interconnect``.  The RMS responses come from the stationary
covariance (Lyapunov equation) and, optionally, from an exact sampled
simulation (:func:`gfs_control.vehicles.white_noise_response`).
"""

import warnings

import numpy as np
import control as ct

from ..families.road import spatial_to_temporal_filter, _positive
from ..noise import _check_stationary, _output_covariance, _stable_ss
from ..simulate import (MAX_SAMPLES, white_noise_response, _check_max_samples,
                       _filter_and_intensity, _n_samples, _rng)

__all__ = ["GOLDEN_CAR", "quarter_car", "RideStudy", "ride_study"]

#: IRI Golden Car, per unit sprung mass (Sayers et al. 1986; ASTM E1926).
GOLDEN_CAR = {"k_t": 653.0, "k_s": 63.3, "c_s": 6.0, "m_u": 0.15}

_OUTPUTS = ("body_acceleration", "suspension_travel", "tyre_deflection")
_UNITS = ("m/s^2", "m", "m")


def quarter_car(m_s=250.0, m_u=0.15 * 250.0, k_s=63.3 * 250.0, c_s=6.0 * 250.0,
                k_t=653.0 * 250.0):
    """Linear 2-DOF quarter-car model with road displacement input.

    Parameters
    ----------
    m_s : float
        Sprung (body) mass, kg.  Default 250.
    m_u : float
        Unsprung (wheel) mass, kg.  Default 37.5 (Golden Car: 0.15 m_s).
    k_s : float
        Suspension stiffness, N/m.  Default 15825 (63.3 m_s).
    c_s : float
        Suspension damping, N s/m.  Default 1500 (6.0 m_s).
    k_t : float
        Tyre stiffness, N/m.  Default 163250 (653 m_s).

    Returns
    -------
    car : control.StateSpace
        Input ``'z_r'`` (road height, m); states ``z_s, v_s, z_u, v_u``;
        outputs ``'body_acceleration'`` (m/s^2), ``'suspension_travel'``
        ``z_s - z_u`` (m) and ``'tyre_deflection'`` ``z_u - z_r`` (m).  Only
        the tyre deflection has a direct feedthrough (``D = -1``).

    References
    ----------
    .. [1] M. W. Sayers, T. D. Gillespie and C. A. V. Queiroz, "The
       International Road Roughness Experiment", World Bank Technical
       Paper 45, 1986 (the Golden Car).
    .. [2] M. W. Sayers, "On the calculation of International Roughness Index
       from longitudinal road profile", Transp. Res. Rec. 1501:1-12, 1995.

    Examples
    --------
    >>> car = gfs.vehicles.quarter_car()
    >>> car.input_labels, car.output_labels[0]
    (['z_r'], 'body_acceleration')
    >>> bool(np.allclose(car.dcgain().ravel(), [0.0, 0.0, 0.0]))
    True
    """
    m_s, m_u, k_s, c_s, k_t = (_positive(name, x) for name, x in (
        ("m_s", m_s), ("m_u", m_u), ("k_s", k_s), ("c_s", c_s), ("k_t", k_t)))
    acc = [-k_s / m_s, -c_s / m_s, k_s / m_s, c_s / m_s]
    A = [[0.0, 1.0, 0.0, 0.0],
         acc,
         [0.0, 0.0, 0.0, 1.0],
         [k_s / m_u, c_s / m_u, -(k_s + k_t) / m_u, -c_s / m_u]]
    B = [[0.0], [0.0], [0.0], [k_t / m_u]]
    C = [acc, [1.0, 0.0, -1.0, 0.0], [0.0, 0.0, 1.0, 0.0]]
    D = [[0.0], [0.0], [-1.0]]
    return ct.ss(A, B, C, D, inputs=["z_r"], outputs=list(_OUTPUTS),
                 states=["z_s", "v_s", "z_u", "v_u"], name="quarter_car")


class RideStudy:
    """Result of :func:`ride_study`.

    Attributes
    ----------
    rms : ndarray, shape (noutputs,)
        RMS of each output from the stationary covariance.  ``inf`` for an
        output with a direct feedthrough of the white noise (e.g. the tyre
        deflection when the road filter is not strictly proper).
    rms_sim : ndarray or None
        RMS of the simulated outputs (NaN where ``rms`` is inf), or None
        without a simulation.
    rms_sim_stderr : ndarray or None
        Standard error of `rms_sim`, from the scatter of the mean square
        over 20 consecutive batches of the record.
    output_labels : list of str
        Names of the outputs, in the order of `rms`.
    units : tuple of str
        Units of the outputs (for the default car).
    covariance : ndarray
        Output covariance ``C P C^T`` (inf on rows with a feedthrough).
    P : ndarray
        Stationary covariance of the states of `sys`.
    sys : control.StateSpace
        The interconnection, input ``'w'`` (white noise), outputs of `car`.
    road : control.StateSpace
        The temporal road filter ``G(s / v) / sqrt(v)``, input ``'w'``,
        output ``'z_r'``.
    car : control.StateSpace
    v : float
        Speed, m/s.
    intensity : float
        Intensity of the white noise ``'w'`` (1/2 for a one-sided road PSD).
    response : control.TimeResponseData or None
        The simulated outputs, if a simulation was run.

    Examples
    --------
    >>> G = ct.tf([0.01], [1, 0.3]) * gfs.road.convergence_factor(3.0)
    >>> study = gfs.ride_study(G, v=10.0)
    >>> isinstance(study, gfs.RideStudy), study.rms.shape
    (True, (3,))
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self):
        parts = ", ".join(f"{k}={r:.4g}" for k, r in zip(self.output_labels,
                                                          self.rms))
        return f"<RideStudy v={self.v:g} m/s, rms: {parts}>"


def ride_study(G_road, v, car=None, *, psd=None, duration=None, dt=None,
               seed=None, max_samples=MAX_SAMPLES):
    """RMS ride responses of a quarter car on a road given by a shaping filter.

    The spatial filter `G_road` (s in rad/m, ``|G(j 2 pi n)|^2 = S(n)``) is
    turned into the temporal filter ``G_t(s) = G(s/v)/sqrt(v)``
    (:func:`gfs_control.families.road.spatial_to_temporal_filter`), whose output under
    white noise of intensity ``q`` (1/2 for a one-sided S per cycle/m, or
    ``fit.noise_intensity`` when the fit itself is passed) has the temporal
    one-sided PSD ``S(f/v)/v``.  It is connected to `car` with
    ``control.interconnect``, and the output covariance is ``C P C^T`` with
    ``A P + P A^T + q B B^T = 0``.  An output with a direct feedthrough
    ``D != 0`` from the white noise (the tyre deflection, if `G_road` is
    biproper, as a fit of a spectrum flat at the top of its band is) has
    infinite variance: its RMS is ``inf`` and
    a ``RuntimeWarning`` says so.  The body acceleration and suspension
    travel of :func:`quarter_car` have no feedthrough from the road, so they
    are finite for any proper road filter.

    Parameters
    ----------
    G_road : SpectrumFit, control.StateSpace or control.TransferFunction
        A fit of the road spectrum (its ``noise_intensity`` is used), or a
        stable continuous SISO spatial road filter, s in rad/m.
    v : float
        Speed, m/s.
    car : control.StateSpace, optional
        Single-input (road height) vehicle model; default :func:`quarter_car`.
    psd : {None, "one-sided", "two-sided"}
        Convention of the road spectrum (per cycle/m) a bare filter
        `G_road` was fitted to, default one-sided; None for a fit, which
        knows its own.
    duration : float, optional
        If given, also simulate this long (s) and estimate the RMS values.
    dt : float, optional
        Sample period of the simulation, s.  Default a quarter of the fastest
        time constant of the interconnection.  The samples are exact for any
        `dt` (:func:`gfs_control.discretize_noise`).
    seed : None, int or numpy.random.Generator
    max_samples : int
        Refuse, before allocating anything, a simulation of more samples
        than this (default ``10**8``).

    Returns
    -------
    RideStudy

    Raises
    ------
    ValueError
        If `G_road` is not a stable continuous SISO filter with finite
        coefficients, `car` is not a stable continuous system with one
        input, the poles of the road at speed `v` and of the car are too far
        apart for a covariance in double precision (ratio 1e10), or
        `duration`/`dt` would give fewer than 2 or more than `max_samples`
        samples.

    Examples
    --------
    >>> G = ct.tf([0.01], [1, 0.3]) * gfs.road.convergence_factor(3.0)
    >>> study = gfs.ride_study(G, v=20.0)
    >>> study.output_labels
    ['body_acceleration', 'suspension_travel', 'tyre_deflection']
    >>> bool(np.all(np.isfinite(study.rms)) and np.all(study.rms > 0))
    True
    """
    v = _positive("v", v)
    sys_road, q, psd = _filter_and_intensity(G_road, psd, "G_road")
    max_samples = _check_max_samples(max_samples)
    rng = _rng(seed)
    road_t = spatial_to_temporal_filter(sys_road, v)
    road = ct.ss(road_t.A, road_t.B, road_t.C, road_t.D, inputs=["w"],
                 outputs=["z_r"], name="road",
                 states=[f"road_x{i}" for i in range(road_t.nstates)])
    car = quarter_car() if car is None else _stable_ss(car, "car")
    if car.ninputs != 1:
        raise ValueError(
            f"car must have one input (road height), got {car.ninputs} inputs")
    # the cascade's poles are the road's at speed v and the car's
    p = np.r_[np.linalg.eigvals(np.asarray(road_t.A, dtype=float)),
              np.linalg.eigvals(np.asarray(car.A, dtype=float))]
    _check_stationary(p, f"the ride model (G_road at v={v:g} m/s, then car)",
                      "; check v (m/s) and the units of G_road (s in rad/m)")
    outputs = list(car.output_labels)
    vehicle = ct.ss(car.A, car.B, car.C, car.D, inputs=["z_r"], outputs=outputs,
                    states=list(car.state_labels), name="car")
    sys = ct.interconnect(
        [road, vehicle], connections=[["car.z_r", "road.z_r"]],
        inplist=["road.w"], inputs=["w"],
        outlist=[f"car.{y}" for y in outputs], outputs=outputs,
        name="ride")
    cov, P, feed = _output_covariance(sys, q)  # also checks stability
    if feed.any():
        names = [outputs[i] for i in np.flatnonzero(feed)]
        warnings.warn(
            f"outputs {names} have a direct feedthrough of the white noise "
            "(the road filter is not strictly proper), so their RMS is "
            "infinite; multiply G_road by gfs.road.convergence_factor() to "
            "roll it off", RuntimeWarning, stacklevel=2)
    rms = np.sqrt(np.diag(cov))

    response = rms_sim = stderr = None
    if duration is not None:
        duration = _positive("duration", duration)
        if dt is None:
            dt = 0.25 / np.max(np.abs(p))
        dt = _positive("dt", dt)
        t = dt * np.arange(_n_samples(duration, dt, "duration", "dt",
                                      max_samples))
        keep = np.flatnonzero(~feed)
        C = np.atleast_2d(np.asarray(sys.C, dtype=float))
        sub = ct.ss(sys.A, sys.B, C[keep], np.zeros((keep.size, 1)),
                    outputs=[outputs[i] for i in keep], name="ride")
        response = white_noise_response(sub, t, intensity=q, seed=rng)
        rms_sim = np.full(len(outputs), np.nan)
        stderr = np.full(len(outputs), np.nan)
        y = response.outputs
        rms_sim[keep] = np.sqrt(np.mean(y ** 2, axis=1))
        nb = 20
        if t.size >= 2 * nb:
            ms = np.mean(y[:, : t.size // nb * nb].reshape(keep.size, nb, -1) ** 2,
                         axis=2)
            stderr[keep] = (np.std(ms, axis=1, ddof=1) / np.sqrt(nb)
                            / (2.0 * rms_sim[keep]))
    return RideStudy(rms=rms, rms_sim=rms_sim, rms_sim_stderr=stderr,
                     output_labels=outputs,
                     units=_UNITS if tuple(outputs) == _OUTPUTS else None,
                     covariance=cov, P=P, sys=sys, road=road, car=car, v=v,
                     intensity=q, response=response)
