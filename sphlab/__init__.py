"""sphlab: a plugin framework for comparing SPH schemes.

How much numerical viscosity does a scheme add, where does it break, and what does it cost?
"""

__version__ = "0.8.0"

from . import cache as _cache  # noqa: E402

# Before any compiled function is loaded: drop cached code compiled from older sources.
_cache.ensure_fresh()
