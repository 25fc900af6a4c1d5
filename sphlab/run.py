"""One run: assemble the plugins a config names, relax, step to t_end, sample, measure.

:func:`simulate` returns everything in memory; :func:`run_to_dir` writes it to a run directory
(sphlab.output). A run that the stability monitor stops is a result (status 'unstable', with
the reason), an exception inside a plugin is a 'failed' run with its traceback: neither raises.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field

import numba
import numpy as np

from . import __version__
from .config import to_dict
from .diagnostics.order import mean_psi6
from .errors import UserError
from .monitor import StabilityMonitor, Unstable, profile_noise
from .registry import registries
from .state import State

FAMILIES_IN_STATE = ("kernel", "viscosity", "wall_model", "orientation", "scene")


@dataclass
class RunResult:
    metrics: dict
    samples: list = field(default_factory=list)  # [(t, centres, u), ...]
    timeseries: list = field(default_factory=list)  # one dict per sample
    snapshots: list = field(default_factory=list)  # [(t, {field: array}), ...]
    traceback: str = ""


def assemble(cfg):
    """Plugins from the config, checked against each other."""
    regs = registries()
    plugins = {fam: regs[fam].create(getattr(cfg, fam)) for fam in regs if hasattr(cfg, fam)}
    scheme = plugins["scheme"]
    for family, why in scheme.incompatible.items():
        if getattr(cfg, family).name in why:
            raise UserError(f"{family}.name: {getattr(cfg, family).name!r} cannot be used with "
                            f"scheme {scheme.name!r}: {why[getattr(cfg, family).name]}")
    return plugins


def _sample(st, scheme, monitor, U) -> tuple[tuple, dict]:
    p, nf = st.p, st.nf
    scheme.density(st, p.x, p.y)  # at x(t), not at the last tentative positions
    centers, u = st.scene.profile(st)
    vx, vy, m = p.vx[:nf], p.vy[:nf], p.m[:nf]
    rho0 = getattr(scheme, "rho0", 1.0)
    row = {
        "t": st.t, "step": st.step,
        "mean_u": float(np.mean(vx)),
        "kinetic_energy": float(0.5 * np.sum(m * (vx * vx + vy * vy))),
        "momentum_x": float(np.sum(m * vx)), "momentum_y": float(np.sum(m * vy)),
        "angular_momentum": float(np.sum(m * (p.x[:nf] * vy - p.y[:nf] * vx))),
        "density_error": float(np.mean(np.abs(p.rho[:nf] - rho0)) / rho0),
        "density_error_max": float(np.max(np.abs(p.rho[:nf] - rho0)) / rho0),
        "max_speed": float(np.sqrt(np.max(vx * vx + vy * vy))),
        "escaped": st.scene.escaped(st),
        "noise": profile_noise(u, U),
        "psi6": mean_psi6(p.x, p.y, st.period, st.nl.table, st.nl.counts, nf, 1.5 * st.scene.params.dx),
    }
    return (st.t, centers, u), row


def _snapshot(st) -> dict:
    return {k: v.copy() for k, v in st.p.arrays().items()}


def simulate(cfg, progress=None) -> RunResult:
    """Run a validated config. ``progress(fraction, text)`` is called as the run advances."""
    numba.set_num_threads(min(cfg.run.threads, numba.config.NUMBA_NUM_THREADS))
    plugins = assemble(cfg)
    scheme, scene = plugins["scheme"], plugins["scene"]
    rng = np.random.default_rng(cfg.seed)
    p, nf, domain = scene.build(plugins["kernel"], rng)
    st = State(p, nf, domain, plugins["kernel"], plugins["viscosity"], plugins["wall_model"],
               plugins["orientation"], scene, skin=getattr(scheme.params, "skin", 0.3))
    t_end = cfg.run.t_end or scene.default_t_end
    every = cfg.run.sample_every or scene.default_sample_every
    dt = scheme.dt
    n_steps = max(int(round(t_end / dt)), 1)
    sample_stride = max(int(round(every / dt)), 1)
    snap_steps = set()
    if cfg.run.snapshots:
        snap_steps = {int(round(k * n_steps / cfg.run.snapshots)) for k in range(1, cfg.run.snapshots + 1)}
    U = scene.reference_speed()
    res = RunResult(metrics={"status": "ok", "status_reason": "", "n_particles": int(nf),
                             "n_wall_particles": int(len(p) - nf), "sphlab_version": __version__})
    t0 = time.perf_counter()
    compile_s = 0.0
    try:
        scheme.prepare(st)
        monitor = StabilityMonitor(cfg.run.monitor, U, scheme.rho0)
        relax = getattr(scheme.params, "relax_steps", 0)
        compile_s += _timed_first_steps(lambda: scheme.relax(st, 1), min(relax, 2))
        scheme.relax(st, max(relax - 2, 0))
        scene.initial_velocity(st.p, nf)
        s, row = _sample(st, scheme, monitor, U)
        res.samples.append(s)
        res.timeseries.append(row)
        t_loop = time.perf_counter()
        first = []
        for k in range(1, n_steps + 1):
            ts = time.perf_counter()
            scheme.step(st)
            if k <= 2:
                first.append(time.perf_counter() - ts)
            monitor.every_step(st)
            if k % sample_stride == 0 or k == n_steps:
                s, row = _sample(st, scheme, monitor, U)
                res.samples.append(s)
                res.timeseries.append(row)
                monitor.at_sample(st, row)
                if progress:
                    progress(k / n_steps, f"t={st.t:.4g}")
            if k in snap_steps:
                res.snapshots.append((st.t, _snapshot(st)))
        loop_compile = max(first[0] - first[1], 0.0) if len(first) == 2 else 0.0
        compile_s += loop_compile
        loop_s = time.perf_counter() - t_loop - loop_compile
    except Unstable as exc:
        res.metrics.update(status="unstable", status_reason=str(exc))
        loop_s = time.perf_counter() - t0
    except UserError:
        raise
    except Exception as exc:  # a plugin's bug must not take a study down with it
        res.metrics.update(status="failed", status_reason=f"{type(exc).__name__}: {exc}")
        res.traceback = traceback.format_exc()
        loop_s = time.perf_counter() - t0
    wall = time.perf_counter() - t0
    res.metrics.update({
        "n_steps": int(st.step), "t_end": float(st.t), "dt": dt,
        "wall_time_s": wall - compile_s, "compile_time_s": compile_s,
        "particle_steps_per_s": (nf * st.step / loop_s) if loop_s > 0 and st.step else 0.0,
        "neighbor_rebuilds": st.stats["rebuilds"],
    })
    if res.metrics["status"] != "failed" and len(res.samples) >= 2:
        try:
            res.metrics.update(_measure(scene, res, plugins["viscosity"].nu))
        except Exception as exc:
            res.metrics.update(status="failed", status_reason=f"measure: {type(exc).__name__}: {exc}")
            res.traceback = traceback.format_exc()
    if res.timeseries:
        ts0, ts1 = res.timeseries[0], res.timeseries[-1]
        res.metrics.update({
            "density_error_final": ts1["density_error"],
            "psi6_initial": ts0["psi6"], "psi6_final": ts1["psi6"],
            "momentum_x_drift": ts1["momentum_x"] - ts0["momentum_x"],
            "angular_momentum_rel_drift": (ts1["angular_momentum"] - ts0["angular_momentum"])
            / (abs(ts0["angular_momentum"]) or 1.0),
            "noise_final": ts1["noise"],
        })
    return res


def _timed_first_steps(one_step, n) -> float:
    """Run n (<= 2) steps; the first one's excess over the second is compile (or cache-load) time."""
    times = []
    for _ in range(n):
        ts = time.perf_counter()
        one_step()
        times.append(time.perf_counter() - ts)
    return max(times[0] - times[1], 0.0) if n == 2 else 0.0


def _measure(scene, res, nu) -> dict:
    out = scene.measure(res.samples, nu)
    return {k: (float(v) if isinstance(v, (float, np.floating, int, np.integer)) else v)
            for k, v in out.items()}


def run_to_dir(cfg, out_dir, progress: bool = True) -> dict:
    """Simulate and write the run directory; returns the metrics."""
    from .output import write_run
    from .progress import ProgressBar

    bar = ProgressBar(f"run {cfg.scene.name}") if progress else None
    res = simulate(cfg, bar.update if bar else None)
    if bar:
        bar.close(res.metrics["status"])
    write_run(out_dir, to_dict(cfg), res, figures=cfg.run.figures)
    return res.metrics
