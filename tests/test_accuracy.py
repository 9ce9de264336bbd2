"""Issue 6: the defaults against SLICOT SB10YD on multi-decade spectra.

The noise-free cases of the benchmark (``benchmarks/cases.py``), each at
orders 2, 4 and 8: the max dB error of ``gfs.fit_spectrum(omega, S,
order=r)`` over the samples is no larger than SB10YD's.  The noisy Welch
case is in ``test_leakage.py``.  Sources of the spectra: the paper's Section
V (split power law, N = 63); Dodds & Robson, J. Sound Vib. 31 (1973) (two
slopes, n0 = 1/(2 pi)); ISO 8608 (class means, waviness 2).
"""

import numpy as np
import pytest
import control as ct

import gfs_control as gfs
from ._util import max_db_error, sb10yd_filter

# road spectra fitted with the defaults: the free fit is kept where holding
# the level below the band costs in-band error, and says how much of its
# variance lies below the band (tests/test_band.py checks those warnings);
# an order-2 fit of Dodds-Robson 2.5/1.5 has 0.73 times the samples'
# in-band variance, and says so (tests/test_numbers.py checks that warning)
pytestmark = pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning",
    "ignore:the filter's variance over the data band:gfs_control.FitWarning",
)


_N = np.logspace(-2, 1, 100)  # cycles/m


def _cases():
    s = ct.tf("s")
    omega, S = gfs.road.road_example()
    yield "road-split", omega, S
    for w1, w2 in ((3.0, 2.0), (2.5, 1.5)):
        yield (f"dodds-robson-{w1}-{w2}", 2 * np.pi * _N,
               gfs.road.dodds_robson(_N, c=1e-6, n0=1 / (2 * np.pi), w1=w1, w2=w2))
    for cls in ("A", "C"):
        yield f"iso8608-{cls}", 2 * np.pi * _N, gfs.road.iso8608_psd(_N, cls)
    wr = np.logspace(-2, 2, 200)
    yield ("resonance+floor", wr,
           gfs.filter_spectrum(1 / (s**2 + 0.1 * s + 1), wr) + 1e-3)


CASES = {name: (w, S) for name, w, S in _cases()}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("order", [2, 4, 8])
def test_defaults_at_least_as_close_as_sb10yd(name, order):
    w, S = CASES[name]
    fit = gfs.fit_spectrum(w, S, order=order)
    assert np.all(fit.G.poles().real < 0) and np.all(fit.G.zeros().real < 0)
    ours = max_db_error(fit.G, w, S)
    peer = max_db_error(sb10yd_filter(w, S, order), w, S)
    assert ours <= peer, (ours, peer)


# extrapolation="free": the filter rises below the band, and says so
@pytest.mark.filterwarnings(
    "ignore:the filter's extrapolation sets:gfs_control.FitWarning",
    "ignore:extrapolation='auto'. holding:gfs_control.FitWarning")
@pytest.mark.parametrize("refine", ["lsq", "minimax"])
def test_road_order_8_within_a_tenth_of_a_db(refine):
    """The paper's road samples, order 8, with the refinement: < 0.1 dB
    (the published filter (35) is 2.9 dB off, SB10YD 0.86 dB)."""
    w, S = CASES["road-split"]
    # the samples alone, as the paper and SB10YD fit them
    fit = gfs.fit_spectrum(w, S, order=8, refine=refine, extrapolation="free")
    assert fit.order == 8 and fit.refined.accepted
    assert max_db_error(fit.G, w, S) < 0.1
    # held level below the band, at a small cost (the default keeps the
    # free fit here: the level costs more than max(0.05 dB, 10 %))
    flat = gfs.fit_spectrum(w, S, order=8, refine=refine, extrapolation="flat")
    assert flat.extrapolation == "flat" and max_db_error(flat.G, w, S) < 0.25
    # the default: flat only where it costs at most max(0.05 dB, 10 %)
    auto = gfs.fit_spectrum(w, S, order=8, refine=refine)
    free_db = max_db_error(fit.G, w, S)
    assert max_db_error(auto.G, w, S) <= free_db + max(0.05, 0.1 * free_db)
