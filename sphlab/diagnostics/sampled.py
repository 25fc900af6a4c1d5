"""Quantities recorded at every sample of a run: a family of small plugins, one file each.

A :class:`Diagnostic` gives, at every sample, a dict of numbers that joins the run's time
series (timeseries.csv), and from the whole series a dict of metrics (metrics.json). They are
published under the entry-point group ``sphlab.diagnostics``, sphlab's own
(:mod:`sphlab.diagnostics.conservation`, :mod:`sphlab.diagnostics.order`) like anyone else's,
and every run records all of them: a new metric is a new file and an entry point, not an
edit of :mod:`sphlab.run`. A diagnostic reads the state and never changes it; the particles'
densities are the summation densities at x(t) when it is called.
"""

from __future__ import annotations

from ..registry import Plugin, Registry, load_group

GROUP = "sphlab.diagnostics"


class Diagnostic(Plugin):
    family = "diagnostic"

    def sample(self, st, scheme) -> dict:
        """Numbers for this sample's row of the time series (plain floats or ints)."""
        return {}

    def summary(self, rows: list[dict], st) -> dict:
        """Metrics from the whole time series (``rows``, one dict per sample, every
        diagnostic's keys in each) and the final state."""
        return {}

    def annotate(self, metrics: dict, st) -> dict:
        """Metrics derived from the run's others (the scene's measures and every summary),
        once all of them are in; default none."""
        return {}


_DIAGNOSTICS: Registry | None = None


def diagnostics(reload: bool = False) -> list[Diagnostic]:
    """An instance of every installed diagnostic, in the order of their names."""
    global _DIAGNOSTICS
    if _DIAGNOSTICS is None or reload:
        _DIAGNOSTICS = load_group(GROUP, "diagnostic")
    return [_DIAGNOSTICS.get(name)() for name in _DIAGNOSTICS.names()]
