"""The names of the package face, ``gfs_control.__all__`` (less the
namespaces): what a user calls.  Everything else public lives one namespace
away, in :mod:`gfs_control.algorithm` or :mod:`gfs_control.vehicles`."""

FACE = (
    "fit_spectrum", "SpectrumFit", "fit_signal", "welch_estimate",
    "fit_spectra", "fit_matrix_spectrum", "MatrixSpectrumFit",
    "shaping_filter", "paper_recipe", "FitWarning", "NotPositiveRealError",
    "filter_spectrum", "discretize_noise", "simulate_profile", "RoadProfile",
    "ride_study", "RideStudy", "save_filter", "load_filter", "FilterInfo",
    "read_spectrum", "plot_fit", "bode_filter", "plot_hsv",
    "fir", "laguerre", "kautz", "takenaka_malmquist",
)
