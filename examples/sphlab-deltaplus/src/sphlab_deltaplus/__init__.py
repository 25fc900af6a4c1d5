"""An example sphlab plugin distribution with a scheme: delta-plus SPH
(:mod:`sphlab_deltaplus.scheme`), WCSPH with particle shifting in a loop of its own
(:mod:`sphlab_deltaplus.shift_loops`, a template that sphlab binds the run's kernel into)."""

from .scheme import DeltaPlus

__all__ = ["DeltaPlus"]
