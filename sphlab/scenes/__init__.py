"""Scenes: the paper's test cases. A scene builds the initial particles and domain, moves its
walls, adds scene-level predictor terms, samples its profile and measures itself against its
analytic reference. It models no more than the measurement needs."""

from .base import Scene

__all__ = ["Scene"]
