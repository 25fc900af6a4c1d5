"""The domain: a box, periodic or open per axis, as a pair of tiny compiled functions.

``period[k] > 0`` makes axis k periodic with that length; ``period[k] == 0`` leaves it open.
The engine's pair loops take every pair displacement from :func:`displacement` (the minimum
image per axis, :func:`min_image`); everything that moves particles calls :func:`wrap` afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np


@dataclass(frozen=True)
class Domain:
    lo: tuple[float, float]
    hi: tuple[float, float]
    periodic: tuple[bool, bool]

    @property
    def size(self) -> np.ndarray:
        return np.array(self.hi, float) - np.array(self.lo, float)

    @property
    def period(self) -> np.ndarray:
        """Period per axis, 0 for an open axis: the array the compiled functions take."""
        return np.where(np.array(self.periodic), self.size, 0.0)

    @property
    def origin(self) -> np.ndarray:
        return np.array(self.lo, float)


@nb.njit(cache=True, inline="always")
def min_image(d, period):
    """Minimum-image component of a displacement along an axis of the given period (an open
    axis: period 0)."""
    # Selects, not a branch, so that the pair loops around it stay vectorisable; the same
    # arithmetic as the branch on either side.
    p = period if period > 0.0 else 1.0
    w = d - p * np.rint(d / p)
    return w if period > 0.0 else d


@nb.njit(cache=True, inline="always")
def displacement(xa, ya, xb, yb, period):
    """r_a - r_b under the minimum-image convention."""
    return min_image(xa - xb, period[0]), min_image(ya - yb, period[1])


@nb.njit(cache=True)
def wrap(x, y, origin, period):
    """Shift positions back into the box along the periodic axes, in place."""
    for i in range(x.size):
        if period[0] > 0.0:
            x[i] = origin[0] + (x[i] - origin[0]) % period[0]
        if period[1] > 0.0:
            y[i] = origin[1] + (y[i] - origin[1]) % period[1]
