"""sphlab: a plugin framework for comparing SPH schemes.

How much numerical viscosity does a scheme add, where does it break, and what does it cost?
"""

__version__ = "0.11.0"

from . import cache as _cache  # noqa: E402

# Before any compiled function is defined: caches that can be written (else a temporary
# folder, said in one line), then drop cached code compiled from older sources.
_moved = _cache.fall_back_if_unwritable()
if _moved:
    import sys as _sys

    print(_moved, file=_sys.stderr)
_cache.ensure_fresh()
