"""Exceptions raised by gfs_control.

All exceptions subclass the built-in :class:`ValueError`, so code that already
catches ``ValueError`` keeps working.
"""

__all__ = ["NotPositiveRealError", "FitWarning"]


class NotPositiveRealError(ValueError):
    """A spectral summand is not strictly positive real.

    Raised when the estimated spectrum ``S(theta) = 2 Re H(e^{j theta})`` of a
    spectral summand `H` is not strictly positive on the whole unit circle, so
    the Riccati equation (30) of Akcay & Turkay has no stabilizing solution
    and no spectral factor exists.

    Attributes
    ----------
    min_value : float
        Minimum of the estimated spectrum on the unit circle.
    theta : float
        Angle (rad, in [0, pi]) at which the minimum occurs.
    omega : float or None
        The same point as an angular frequency, when the bilinear scaling
        is known (``omega = lam * tan(theta / 2)``).

    Examples
    --------
    >>> err = gfs.NotPositiveRealError("not positive", min_value=-1e-3,
    ...                                theta=3.0)
    >>> isinstance(err, ValueError), err.min_value
    (True, -0.001)
    """

    def __init__(self, message, *, min_value=None, theta=None, omega=None):
        super().__init__(message)
        self.min_value = min_value
        self.theta = theta
        self.omega = omega

    @classmethod
    def at_minimum(cls, minimum, template, *, omega=None):
        """The error at a spectrum's minimum.

        `template` is formatted with the minimum's ``value`` and ``theta``
        (and `omega`); the attributes are set from them.

        Examples
        --------
        >>> m = gfs.algorithm.SpectrumMinimum(-0.5, 3.0, [])
        >>> err = gfs.NotPositiveRealError.at_minimum(
        ...     m, "spectrum reaches {value:.3g} at theta={theta:.3g}")
        >>> str(err), err.min_value
        ('spectrum reaches -0.5 at theta=3', -0.5)
        """
        return cls(template.format(value=minimum.value, theta=minimum.theta,
                                   omega=omega),
                   min_value=minimum.value, theta=minimum.theta, omega=omega)


class FitWarning(UserWarning):
    """A fit missed what it promised (for example ``tol_db`` with
    ``order=None``); the message gives the measured figure.

    Examples
    --------
    >>> issubclass(gfs.FitWarning, UserWarning)
    True
    """
