"""The steps of Algorithm 3, one module a step, in the order a fit runs them.

This wing imports nothing of the package above it but its exceptions: the
bilinear map (:mod:`~gfs_control.pipeline.bilinear`), the orthonormal bases
(:mod:`~gfs_control.pipeline.basis`), frequency responses
(:mod:`~gfs_control.pipeline.response`), coefficients (26)-(28) and (34)
(:mod:`~gfs_control.pipeline.coefficients`), the spectral summand (25)
(:mod:`~gfs_control.pipeline.summand`), reductions
(:mod:`~gfs_control.pipeline.reduction`), the positive-real test and its
enforcement (:mod:`~gfs_control.pipeline.positivity`), the Riccati factor
(30)-(32) (:mod:`~gfs_control.pipeline.factor`), basis placement and priors,
window leakage, the refinement's objective and solvers, samples, the one
measure of a candidate (:mod:`~gfs_control.pipeline.score`), the stages
(:mod:`~gfs_control.pipeline.stages`), the band checks and the likelihood of
an estimate.  Each step takes a scalar spectrum or a p x p density matrix.
Their public names are collected in :mod:`gfs_control.algorithm`
(``gfs.algorithm``).
"""
