"""The protocol every road profile follows, and the scaled-profile wrapper.

A road profile is the elevation r(x) (m, positive up) of the running surface as a
function of the longitudinal coordinate x (m) along the travel path; the contact
equations need r, its slope dr/dx (dimensionless) and its curvature d2r/dx2 (1/m).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pyvbi.errors import NumericalError
from pyvbi.road import _checks

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


class Profile(ABC):
    """Abstract road profile: elevation r(x) (m) and its first two x-derivatives.

    A concrete profile is a frozen dataclass and must provide:

    ``evaluate(x)``
        ``(r, dr/dx, d2r/dx2)`` for positions ``x`` (m) of any shape, vectorised.
    ``describe()``
        One line for logs and result metadata.

    It may override ``check_covers`` (only profiles of finite extent need to) and
    ``scaled`` (when a scaled copy of the same type is natural, e.g. a bump of another
    height); the defaults accept any range and wrap the profile in :class:`Scaled`.
    """

    @abstractmethod
    def evaluate(self, x: ArrayLike) -> Triple:
        """Elevation, slope and curvature at the positions ``x``.

        Parameters
        ----------
        x : array_like of float, any shape
            Positions along the travel path (m).

        Returns
        -------
        r : ndarray, same shape as ``x``
            Elevation (m, positive up).
        dr : ndarray, same shape as ``x``
            Slope dr/dx (dimensionless).
        d2r : ndarray, same shape as ``x``
            Curvature d2r/dx2 (1/m).
        """

    @abstractmethod
    def describe(self) -> str:
        """One line describing the profile, e.g. for a result's metadata."""

    def check_covers(self, x_min: float, x_max: float) -> None:
        """Raise :class:`~pyvbi.errors.ConfigError` unless defined over [x_min, x_max] (m).

        Profiles of infinite extent (all but measured files) accept any range.
        """
        return None

    def scaled(self, factor: float) -> Profile:
        """A new profile with elevations (and so slopes and curvatures) times ``factor``.

        Parameters
        ----------
        factor : float
            Finite multiplier (dimensionless); 0 gives a smooth road, a negative value
            mirrors the profile about r = 0.
        """
        return Scaled(self, _checks.real("road.scale", factor))


def as_positions(x: ArrayLike) -> np.ndarray:
    """``x`` as a float64 array (m), refusing non-finite positions.

    Raises
    ------
    NumericalError
        If any position is NaN or infinite (usually a diverged solution upstream).
    """
    arr = np.asarray(x, dtype=np.float64)
    if not np.isfinite(arr).all():
        raise NumericalError(
            "road profile evaluated at a non-finite position x; the vehicle positions "
            "are NaN or infinite (did the solution diverge?)."
        )
    return arr


@dataclass(frozen=True)
class Scaled(Profile):
    """A profile whose elevations are those of ``base`` times ``factor``.

    Parameters
    ----------
    base : Profile
        The profile being scaled.
    factor : float
        Finite multiplier (dimensionless).

    Examples
    --------
    >>> from pyvbi.road import ISO8608
    >>> ISO8608("A", seed=1).scaled(0.5).describe()
    'ISO 8608 class A (Gd(n0)=16e-6 m^3, seed 1, 0.01-10 cycles/m) scaled by 0.5'
    """

    base: Profile
    factor: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "factor", _checks.real("road.scale", self.factor))

    def evaluate(self, x: ArrayLike) -> Triple:
        r, dr, d2r = self.base.evaluate(x)
        return self.factor * r, self.factor * dr, self.factor * d2r

    def check_covers(self, x_min: float, x_max: float) -> None:
        self.base.check_covers(x_min, x_max)

    def scaled(self, factor: float) -> Profile:
        return Scaled(self.base, self.factor * _checks.real("road.scale", factor))

    def describe(self) -> str:
        return f"{self.base.describe()} scaled by {self.factor:g}"
