"""The rows of the quick benchmark outside issue 22's tolerance of their
c248204 figure, measured by what each fit optimizes.

Issue 22 asks every row of ``run.py`` to be within max(0.05 dB, 10 %) of
the c248204 default's figure or better.  Two rows are not, both Welch
estimates: road-welch r=2 and ar2-welch r=4.  The table's figure is the
largest error against the true spectrum (ar2-welch: at the peak bin),
which is not what either fit minimizes.  This script prints, for this tree
and for c248204 (imported beside it, ``ab.import_revision``):

the order returned, the table's figure, the RMS error against the true
spectrum over the whole band, and the mean Whittle deviance per bin of the
estimate, ``mean(S/E - ln(S/E) - 1)`` with ``E = |G|^2`` (no window model:
an outside measure, not the package's).

Usage::

    python benchmarks/accuracy_rows.py
"""

import _env  # noqa: F401  (sets BLAS threads before numpy is imported)

import tempfile
import warnings

import numpy as np

import gfs_control as gfs

from ab import import_revision
from cases import make_cases
from methods import score


def _whittle(G, case):
    """Mean Whittle deviance per bin of the estimate under ``|G|^2``."""
    m = case.S > 0
    E = gfs.filter_spectrum(G, case.omega[m])
    x = case.S[m] / E
    return float(np.mean(x - np.log(x) - 1.0))


def main():
    base = import_revision("c248204", tempfile.mkdtemp())
    cases = {c.name: c for c in make_cases(quick=True)}
    revs = (("c248204", base), ("this tree", gfs))
    warnings.simplefilter("ignore")

    print("| case | order asked | revision | order | table figure (dB) "
          "| rms vs truth, whole band (dB) | Whittle deviance per bin |")
    print("|---|---|---|---|---|---|---|")
    for cname, order in (("road-welch", 2), ("ar2-welch", 4)):
        c = cases[cname]
        for name, mod in revs:
            G = mod.fit_spectrum(c.omega, c.S, order=order).G
            table = score(G, c.omega, c.S_true, c.mask)["max_db"]
            rms = score(G, c.omega, c.S_true)["rms_db"]
            print(f"| {cname} | {order} | {name} | {len(G.poles())} | {table:.3f} "
                  f"| {rms:.3f} | {_whittle(G, c):.4f} |")


if __name__ == "__main__":
    main()
