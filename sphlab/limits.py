"""Size guards: a config whose run cannot fit in this machine, or cannot mean anything, is
refused at validation with the estimate, before anything is allocated.

The particle count comes from the scene itself, built at a coarser spacing (a few thousand
particles) and scaled by the spacing ratio squared (every scene is 2-D: its fluid and its wall
layers both fill fixed areas). The memory estimate adds the neighbour table, which grows with
the neighbours per particle, pi (radius + skin)^2 / (dx dy), and dominates when dx is small
against the kernel.
"""

from __future__ import annotations

import json
import math
import os
from functools import lru_cache

import numpy as np

# The neighbour list allocates int32 rows of 1.25 x the longest one, and rebuilds into a new
# table while the old one lives; about 60 float64 arrays per particle (particles, state, scheme).
_TABLE_BYTES_PER_NEIGHBOUR = 4 * 1.25 * 2
_BYTES_PER_PARTICLE = 60 * 8
# A probe this big is cheap to build and large enough that the scaling is a few % off at most.
_PROBE_PARTICLES = 2000
# More steps than this is a mistake (dt tiny against t_end), not a run anyone waits for.
MAX_STEPS = 100_000_000


def available_memory() -> int | None:
    """Bytes this machine can give a new process now (MemAvailable), None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _count(scene, kernel) -> int:
    return len(scene.build(kernel, np.random.default_rng(0))[0])


def _key(plugin) -> tuple:
    return type(plugin), json.dumps(plugin.params.model_dump(mode="json"), sort_keys=True)


@lru_cache(maxsize=256)
def _estimate(scene_key: tuple, kernel_key: tuple) -> int:
    """Particles (fluid and wall) of the scene at its spacing, estimated from coarse builds."""
    (scene_cls, scene_json), (kernel_cls, kernel_json) = scene_key, kernel_key
    params = scene_cls.Params(**json.loads(scene_json))
    kernel = kernel_cls(kernel_cls.Params(**json.loads(kernel_json)))
    dx = params.dx
    # Coarse to fine, from 8 kernel radii (a handful of particles) down to the real spacing.
    probe = max(dx, 8 * kernel.radius)
    while True:
        n = None
        try:
            n = _count(scene_cls(params.model_copy(update={"dx": probe})), kernel)
        except Exception:  # too coarse for this scene's geometry: go finer
            pass
        if probe <= dx:
            return n if n is not None else 0
        if n is not None and n >= _PROBE_PARTICLES:
            return int(round(n * (probe / dx) ** 2))
        probe = max(probe / 2, dx)


def estimate(plugins: dict) -> tuple[int, int]:
    """(particles, bytes) a run of these plugins needs, roughly (within a factor ~1.5)."""
    scene, kernel = plugins["scene"], plugins["kernel"]
    if not hasattr(scene.params, "dx"):
        return 0, 0
    n = _estimate(_key(scene), _key(kernel))
    scheme = plugins.get("scheme")
    skin = scheme.skin if scheme is not None else 0.0
    dx, dy = scene.lattice_spacing()
    neighbours = math.pi * (kernel.radius + skin) ** 2 / (dx * dy)
    return n, int(n * (_BYTES_PER_PARTICLE + _TABLE_BYTES_PER_NEIGHBOUR * neighbours))


def _gib(n: int) -> str:
    return f"{n / 2**30:.3g} GiB"


def check(cfg, plugins: dict, size: bool = True) -> tuple[list[str], list[str]]:
    """(problems of the run's duration, of its size), one line each naming the keys to change;
    the size (particles, memory) only with ``size``: at the edge, where the user's command
    starts, not in a worker, whose free memory other runs share."""
    problems = []
    scheme, scene = plugins.get("scheme"), plugins.get("scene")
    dt = getattr(scheme, "dt", None)
    duration = getattr(scene, "duration", None)  # any Scene has it; a stand-in may not
    t_end = cfg.run.t_end or (duration(plugins)[0] if duration else None)
    if dt and t_end:
        if dt > t_end:
            problems.append(f"scheme.dt: {dt:g} is longer than the run (run.t_end = {t_end:g}): "
                            f"lower scheme.dt or raise run.t_end")
        elif t_end / dt > MAX_STEPS:
            problems.append(f"scheme.dt: {dt:g} makes {t_end / dt:.3g} steps to run.t_end = "
                            f"{t_end:g}, more than {MAX_STEPS:g}: raise scheme.dt or lower run.t_end")
    if scene is None or "kernel" not in plugins or not size:
        return problems, []
    duration, problems = problems, []
    n, need = estimate(plugins)
    cap = getattr(cfg.run, "max_particles", None)
    if cap is not None and n > cap:
        problems.append(f"scene.dx: {scene.params.dx:g} makes about {n:.3g} particles, more than "
                        f"run.max_particles = {cap}: raise scene.dx or run.max_particles")
    free = available_memory()
    if free is not None and need > free:
        problems.append(f"scene.dx: {scene.params.dx:g} makes about {n:.3g} particles, which "
                        f"need about {_gib(need)} of memory; this machine has {_gib(free)} "
                        f"available: raise scene.dx (and kernel.h with it)")
    return duration, problems
