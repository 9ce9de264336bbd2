"""Spectrum families, each a namespace on the package face: road spectra
(:mod:`gfs_control.families.road`, ``gfs.road``), wind
(:mod:`gfs_control.families.wind`, ``gfs.wind``) and waves
(:mod:`gfs_control.families.waves`, ``gfs.waves``).

They import only the frequency responses of the pipeline.
"""

from . import road, wind, waves  # noqa: F401
