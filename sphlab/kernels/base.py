"""The kernel plugin contract."""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from ..registry import Params, Plugin
from .symmetrization import PAIRS


class KernelParams(Params):
    # Smoothing length h in units of the initial particle spacing (the paper: h = spacing = 1).
    h: float = Field(1.0, gt=0, description="smoothing length (the particle spacing is 1)")


class Kernel(Plugin):
    """A kernel: ``shape(q)`` and ``dshape(q)`` are numba-compiled functions of one float.

    Subclasses set ``support`` (the q where the shape reaches zero), ``sigma`` (so that
    sigma * w(|u|) integrates to 1 over the plane) and, if not circular, :meth:`axes`.
    """

    family = "kernel"
    Params = KernelParams
    support: ClassVar[float] = 2.0
    sigma: ClassVar[float] = 1.0
    shape = None  # staticmethod(numba dispatcher): q -> w(q)
    dshape = None  # numba dispatcher: q -> dw/dq

    def pair_functions(self):
        """The compiled (pair W, pair grad W) the engine binds for this kernel: an anisotropic
        kernel's ``pair`` parameter chooses; a circular one has nothing to choose."""
        return PAIRS[getattr(self.params, "pair", "mean_kernel")]

    def axes(self) -> tuple[float, float]:
        """Scales (a, b) along the kernel's major and minor axes; a * b sets det(G) = 1/(a b)."""
        return self.params.h, self.params.h

    @property
    def anisotropic(self) -> bool:
        a, b = self.axes()
        return a != b

    @property
    def radius(self) -> float:
        """Radius of the circle that holds the support in any orientation."""
        return self.support * max(self.axes())
