"""sphlab-wendland: the Wendland C2 kernel as a sphlab plugin (entry point group sphlab.kernels)."""

from .kernel import WendlandC2Kernel, wendland_c2_dshape, wendland_c2_shape

__all__ = ["WendlandC2Kernel", "wendland_c2_shape", "wendland_c2_dshape"]
