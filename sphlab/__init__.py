"""sphlab: a plugin framework for comparing SPH schemes.

How much numerical viscosity does a scheme add, where does it break, and what does it cost?
"""

__version__ = "0.1.0"
