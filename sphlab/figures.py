"""Figures of one run: the profile evolution that corresponds to the paper's figure of the case."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.special import erfc  # noqa: E402

from .files import atomic_path  # noqa: E402


def _reference(cfg, metrics, coord, t, c):
    """The scene's analytic profile at time t, where there is one (erfc for the Rayleigh flow)."""
    if cfg["scene"]["name"] == "rayleigh" and metrics.get("nu"):
        nu, U = metrics["nu"], cfg["scene"].get("u_wall", 1.0)
        return U * erfc(np.maximum(c, 0) / (2 * np.sqrt(nu * t))) if t > 0 else None
    return None


def profile_evolution(path: Path, samples, cfg: dict, metrics: dict, coord: str) -> None:
    """u / U against the profile coordinate at every sample, the analytic profile dashed and
    named in the legend (outside the axes, so that it never covers the profiles)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.2, 5.0), layout="constrained")
    cmap = plt.get_cmap("viridis")
    n = len(samples)
    U = _speed(cfg, samples, coord)
    reference = False
    for k, (t, c, u) in enumerate(samples):
        color = cmap(k / max(n - 1, 1))
        ax.plot(u / U, c, "o-", ms=2.5, lw=1, color=color, label=f"t = {t:g}")
        ref = _reference(cfg, metrics, coord, t, c)
        if ref is not None:
            ax.plot(ref / U, c, "--", lw=0.8, color=color)
            reference = True
    if reference:  # one entry, after the times, for the dashed curve of each
        ax.plot([], [], "--", lw=0.8, color="0.4", label="theory U erfc(y / 2 sqrt(nu t))")
    if coord == "r":
        t0, c0, u0 = samples[0]
        ok = np.isfinite(u0)
        # solid-body rotation with the free vortex's angular momentum: the inviscid end state
        omega = np.trapezoid(u0[ok] * c0[ok] ** 2, c0[ok]) / np.trapezoid(c0[ok] ** 3, c0[ok])
        ax.plot(omega * c0 / U, c0, ":", color="k", label="solid body, same angular momentum")
    title = f"{cfg['scene']['name']}, kernel {cfg['kernel']['name']}, walls {cfg['wall_model']['name']}"
    ax.set_title(title + f", status {metrics.get('status')}", fontsize=9)
    ax.set_xlabel("u_theta / U" if coord == "r" else "u / U")
    ax.set_ylabel(f"{coord} (scene units)")
    fig.legend(loc="outside right upper", fontsize=6, ncol=1 if n <= 24 else 2)
    with atomic_path(path) as tmp:  # .<name>.<random>.tmp.png, renamed into place
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def _speed(cfg, samples, coord) -> float:
    """The velocity scale U: the scene's wall or initial speed, else the largest sampled."""
    scene = cfg["scene"]
    for key in ("u_wall", "u0"):
        if scene.get(key):
            return float(scene[key])
    top = max((np.nanmax(np.abs(u)) for _, _, u in samples if np.isfinite(u).any()), default=1.0)
    return float(top) or 1.0
