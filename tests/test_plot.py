"""Plots return their axes and draw the data they are given (issue 4, item 4)."""

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
import control as ct

import gfs_control as gfs

W = np.logspace(-1, 1, 30)
S = (4 + W**2) / (1 + W**2)  # |(s + 2)/(s + 1)|^2


@pytest.fixture(scope="module")
def fit():
    return gfs.fit_spectrum(W, S, order=1)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


@pytest.mark.parametrize("cycles", [False, True])
def test_plot_fit_draws_data_fit_and_error(fit, cycles):
    axs = gfs.plot_fit(fit, cycles=cycles, label="fit")
    assert isinstance(axs, np.ndarray) and axs.shape == (2,)
    assert all(isinstance(a, matplotlib.axes.Axes) for a in axs)
    ax_s, ax_e = axs
    assert ax_s.get_xscale() == ax_s.get_yscale() == "log"
    assert ax_e.get_xscale() == "log" and "dB" in ax_e.get_ylabel()
    assert ax_s.get_shared_x_axes().joined(ax_s, ax_e)
    x = fit.omega / (2 * np.pi) if cycles else fit.omega
    data = _line(ax_s, "data")
    np.testing.assert_allclose(data.get_xdata(), x)
    np.testing.assert_allclose(data.get_ydata(), S)
    curve = _line(ax_s, "fit")
    xc = np.asarray(curve.get_xdata()) * (2 * np.pi if cycles else 1)
    np.testing.assert_allclose(curve.get_ydata(), gfs.filter_spectrum(fit.G, xc),
                               rtol=1e-8)
    err = _line(ax_e, "fit")
    np.testing.assert_allclose(err.get_xdata(), x)
    np.testing.assert_allclose(err.get_ydata(), fit.error_db())
    np.testing.assert_allclose(
        err.get_ydata(), 10 * np.log10(gfs.filter_spectrum(fit.G, W) / S),
        rtol=1e-6, atol=1e-9)
    assert "cycles" in ax_e.get_xlabel() if cycles else "rad" in ax_e.get_xlabel()


def test_plot_fit_honors_ax_and_omega(fit):
    fig, pair = plt.subplots(2, 1, sharex=True)
    w = np.logspace(-2, 2, 7)
    axs = fit.plot(ax=pair, omega=w, label="a", show_data=False)
    assert axs[0] is pair[0] and axs[1] is pair[1]
    assert len(fig.axes) == 2
    np.testing.assert_allclose(_line(axs[0], "a").get_xdata(), w)
    assert not [ln for ln in axs[0].get_lines() if ln.get_label() == "data"]
    # a second fit on the same axes
    gfs.plot_fit(fit, ax=axs, label="b")
    assert {"a", "b"} <= {ln.get_label() for ln in pair[0].get_lines()}


def test_plot_fit_skips_nonpositive_samples():
    rng = np.random.default_rng(0)
    s = S + 0.5 * rng.standard_normal(S.size)
    s[3] = -0.1
    fit = gfs.fit_spectrum(W, s, order=1)
    axs = gfs.plot_fit(fit)
    assert np.all(_line(axs[0], "data").get_ydata() > 0)


def test_plot_fit_rejects_wrong_ax(fit):
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="ax must be a pair of Axes"):
        gfs.plot_fit(fit, ax=ax)


@pytest.mark.parametrize("cycles", [False, True])
def test_bode_filter(fit, cycles):
    fig, pair = plt.subplots(2, 1)
    axs = gfs.bode_filter(fit.G, ax=pair, data=(W, S), cycles=cycles,
                          label="G")
    assert axs.shape == (2,) and axs[0] is pair[0] and axs[1] is pair[1]
    scale = 1 / (2 * np.pi) if cycles else 1.0
    data = _line(axs[0], r"$\sqrt{S}$ (data)")
    np.testing.assert_allclose(data.get_xdata(), W * scale)
    np.testing.assert_allclose(data.get_ydata(), np.sqrt(S))
    mag = _line(axs[0], "G")
    wm = np.asarray(mag.get_xdata()) / scale
    resp = ct.frequency_response(fit.G, wm)
    np.testing.assert_allclose(mag.get_ydata(), resp.magnitude, rtol=1e-8)
    assert len(axs[1].get_lines()) >= 1  # phase


def test_bode_filter_new_figure():
    axs = gfs.bode_filter(ct.tf([1], [1, 1]))
    assert axs.shape == (2,) and axs[0].get_lines()


def test_plot_hsv(fit):
    fig, ax = plt.subplots()
    out = gfs.plot_hsv(fit, ax=ax)
    assert out is ax and ax.get_yscale() == "log"
    pts = _line(ax, "Hankel singular values")
    hsv = fit.hsv[fit.hsv > 0]
    np.testing.assert_allclose(pts.get_ydata(), hsv)
    np.testing.assert_allclose(pts.get_xdata(), np.arange(1, hsv.size + 1))


def test_plot_hsv_stochastic(fit):
    if getattr(fit, "ssv", None) is None:
        with pytest.raises(ValueError, match="no stochastic singular values"):
            gfs.plot_hsv(fit, which="stochastic")
    else:
        ax = gfs.plot_hsv(fit, which="stochastic")
        pts = _line(ax, "stochastic singular values")
        np.testing.assert_allclose(pts.get_ydata(), fit.ssv[fit.ssv > 0])
    with pytest.raises(ValueError, match="which must be one of"):
        gfs.plot_hsv(fit, which="bogus")


def test_plot_fit_units_quantity_and_a_band_for_many_samples():
    w = np.logspace(-1, 1, 2000)
    rng = np.random.default_rng(0)
    S_noisy = (4 + w**2) / (1 + w**2) * rng.chisquare(32, w.size) / 32
    big = gfs.fit_spectrum(w, S_noisy, order=1)
    ax_s, ax_e = gfs.plot_fit(big, units="s", quantity="V$^2$/Hz")
    assert "[rad/s]" in ax_e.get_xlabel() and "V$^2$/Hz" in ax_s.get_ylabel()
    # 2000 samples: the error panel is a band over 200 bins, not 2000 dots
    assert len(ax_e.collections) == 1
    assert all(len(ln.get_xdata()) <= 200 for ln in ax_e.get_lines())
    f = np.logspace(-2, 1, 40)
    hz = gfs.fit_spectrum(f, 1 / (1 + (2 * np.pi * f) ** 2), cycles=True,
                          order=1)
    assert gfs.plot_fit(hz, units="s")[1].get_xlabel() == "frequency [Hz]"


# -- units and names on every axis (issue 21) ------------------------------

F = np.logspace(-2, 1, 40)                      # Hz
S_F = 1 / (1 + (2 * np.pi * F) ** 2)            # one-sided, per Hz


@pytest.fixture(scope="module")
def hz_fit():
    return gfs.fit_spectrum(F, S_F, cycles=True, order=1)


@pytest.fixture(scope="module")
def named_fit():
    return gfs.fit_spectrum(W, S, order=1, inputs="w", outputs="d",
                            name="disturbance")


def _no_empty_panel(fig):
    for a in fig.axes:
        assert a.get_lines() or a.collections, a


@pytest.mark.parametrize("units, rad, cyc", [
    (None, r"$\omega$ [rad/unit]", "n [cycles/unit]"),
    ("m", r"$\omega$ [rad/m]", "n [cycles/m]"),
    ("s", r"$\omega$ [rad/s]", "frequency [Hz]"),
])
def test_plot_fit_axis_in_the_fits_unit(fit, hz_fit, units, rad, cyc):
    assert fit.plot(units=units)[1].get_xlabel() == rad
    assert hz_fit.plot(units=units)[1].get_xlabel() == cyc   # fit.cycles
    assert fit.plot(units=units, cycles=True)[1].get_xlabel() == cyc
    assert hz_fit.plot(units=units, cycles=False)[1].get_xlabel() == rad


def test_plot_fit_title_is_the_filters_name(fit, named_fit):
    assert fit.G.name.startswith("sys[")
    assert fit.plot()[0].get_title() == "shaping filter"
    axs = named_fit.plot()
    assert axs[0].get_title() == "disturbance"
    _no_empty_panel(axs[0].figure)
    assert fit.plot(title="road")[0].get_title() == "road"
    assert fit.plot(title=False)[0].get_title() == ""
    # axes the caller titled keep their title
    fig, pair = plt.subplots(2, 1, sharex=True)
    pair[0].set_title("mine")
    gfs.plot_fit(named_fit, ax=pair)
    assert pair[0].get_title() == "mine"


@pytest.mark.parametrize("bad", [3, "", "  "])
def test_units_must_be_a_string(fit, bad):
    with pytest.raises(ValueError, match="units must be a non-empty string"):
        gfs.plot_fit(fit, units=bad)
    with pytest.raises(ValueError, match="units must be a non-empty string"):
        gfs.bode_filter(fit, units=bad)


def test_bode_filter_of_a_bare_system_is_in_rad_per_unit():
    G = ct.tf([1], [1, 1])
    axs = gfs.bode_filter(G)
    assert axs[1].get_xlabel() == r"$\omega$ [rad/unit]"
    assert axs[0].get_title() == "shaping filter"
    assert not axs[0].figure.get_suptitle()          # no "Bode plot for sys[N]"
    axs = gfs.bode_filter(G, units="s", cycles=True)
    assert axs[1].get_xlabel() == "frequency [Hz]"
    axs = gfs.bode_filter(ct.tf([1], [1, 1], name="gust"), units="m",
                          plot_phase=False)
    assert axs.shape == (1,)
    assert axs[0].get_xlabel() == r"$\omega$ [rad/m]"
    assert axs[0].get_title() == "gust"


def test_bode_filter_of_a_fit(named_fit, hz_fit):
    axs = gfs.bode_filter(named_fit, units="s")
    assert axs[0].get_title() == "disturbance"
    assert axs[1].get_xlabel() == r"$\omega$ [rad/s]"
    data = _line(axs[0], r"$\sqrt{S}$ (data)")     # the fit's samples
    np.testing.assert_allclose(data.get_xdata(), W)
    np.testing.assert_allclose(data.get_ydata(), np.sqrt(S))
    assert _line(axs[0], "disturbance")             # the legend names G
    _no_empty_panel(axs[0].figure)
    # cycles from the fit: the axis and the samples in Hz
    axs = gfs.bode_filter(hz_fit, units="s")
    assert axs[1].get_xlabel() == "frequency [Hz]"
    assert axs[0].get_title() == "shaping filter"
    np.testing.assert_allclose(
        _line(axs[0], r"$\sqrt{S}$ (data)").get_xdata(), F, rtol=1e-12)
    mag = _line(axs[0], "shaping filter")
    f = np.asarray(mag.get_xdata())
    np.testing.assert_allclose(
        mag.get_ydata() ** 2, 1 / (1 + (2 * np.pi * f) ** 2), rtol=1e-3)
    axs = gfs.bode_filter(hz_fit, data=False, cycles=False, title="G")
    assert [ln.get_label() for ln in axs[0].get_lines()] == ["shaping filter"]
    assert axs[1].get_xlabel() == r"$\omega$ [rad/unit]"
    assert axs[0].get_title() == "G"


def test_bode_filter_draws_a_new_figure_each_call():
    a1 = gfs.bode_filter(ct.tf([1], [1, 1], name="first"))
    a2 = gfs.bode_filter(ct.tf([1], [1, 2]))
    assert a1[0].figure is not a2[0].figure
    assert a2[0].get_title() == "shaping filter"


def test_plot_hsv_title(named_fit):
    assert gfs.plot_hsv(named_fit).get_title() == "disturbance"


@pytest.fixture(scope="module")
def matrix_fits():
    G0 = ct.ss(-1.0, [[1.0, 0.0]], [[1.0], [0.5]], np.eye(2))
    Phi = gfs.algorithm.matrix_filter_spectrum(G0, W)
    plain = gfs.fit_spectrum(W, Phi)
    named = gfs.fit_spectrum(W / (2 * np.pi), Phi, cycles=True,
                             outputs=["left", "right"], name="two tracks")
    return plain, named


def test_matrix_plot_has_units_and_no_empty_panel(matrix_fits):
    plain, named = matrix_fits
    axs = plain.plot(units="m")
    assert axs.shape == (2, 2)
    fig = axs[0, 0].figure
    assert len(fig.axes) == 4
    _no_empty_panel(fig)
    for a in axs.ravel():
        assert a.get_visible()
        assert any(ln.get_label() == "data" for ln in a.get_lines())
    for a in axs[-1]:
        assert a.get_xlabel() == r"$\omega$ [rad/m]"
    assert [a.get_title() for a in axs.ravel()] == [
        "auto-spectrum 0", "phase 0-1", "coherence 1-0", "auto-spectrum 1"]
    assert fig.get_suptitle() == "shaping filter"
    # the phase panel: the cross-spectrum's phase, data and fit
    fitted = [ln for ln in axs[0, 1].get_lines() if ln.get_label() != "data"]
    assert fitted and np.all(np.abs(np.asarray(fitted[0].get_ydata())) <= 180)
    axs = named.plot()                       # cycles from the fit
    for a in axs[-1]:
        assert a.get_xlabel() == "n [cycles/unit]"
    assert axs[0, 0].get_title() == "auto-spectrum left"
    assert axs[1, 0].get_title() == "coherence right-left"
    assert axs[0, 0].figure.get_suptitle() == "two tracks"


def test_matrix_plot_through_plot_fit_and_given_axes(matrix_fits):
    plain, _ = matrix_fits
    fig, grid = plt.subplots(2, 2)
    axs = gfs.plot_fit(plain, ax=grid, units="s", title="wind")
    assert axs[0, 0] is grid[0, 0] and fig.get_suptitle() == "wind"
    assert axs[1, 1].get_xlabel() == r"$\omega$ [rad/s]"
    _no_empty_panel(fig)
    with pytest.raises(ValueError, match="2 x 2 array of Axes"):
        plain.plot(ax=grid[0])
