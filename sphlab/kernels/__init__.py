"""Kernel plugins: one radial shape, evaluated through a per-particle tensor G.

Following SPHinXsys's anisotropic kernel, every kernel is W(r) = sigma det(G) w(|G r|):
a dimensionless shape w(q) with compact support q < support and a 2-D normalisation sigma,
seen through a per-particle tensor G. A circular kernel has G = I/h; an elliptic one scales the
major and minor axes differently and turns with the particle's orientation. A kernel plugin
gives only the shape (compiled), its support and sigma, and the semi-axis scales; an
orientation strategy gives the angle; :mod:`sphlab.kernels.tensor` turns both into G.
"""

from .base import Kernel

__all__ = ["Kernel"]
