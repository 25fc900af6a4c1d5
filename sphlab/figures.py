"""Figures of one run: the profile evolution that corresponds to the paper's figure of the case."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.special import erfc  # noqa: E402


def _reference(cfg, metrics, coord, t, c):
    """The scene's analytic profile at time t, where there is one (erfc for the Rayleigh flow)."""
    if cfg["scene"]["name"] == "rayleigh" and metrics.get("nu"):
        nu, U = metrics["nu"], cfg["scene"].get("u_wall", 1.0)
        return U * erfc(np.maximum(c, 0) / (2 * np.sqrt(nu * t))) if t > 0 else None
    return None


def profile_evolution(path: Path, samples, cfg: dict, metrics: dict, coord: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 5.5))
    cmap = plt.get_cmap("viridis")
    n = len(samples)
    for k, (t, c, u) in enumerate(samples):
        color = cmap(k / max(n - 1, 1))
        ax.plot(u, c, "o-", ms=2.5, lw=1, color=color, label=f"t = {t:g}")
        ref = _reference(cfg, metrics, coord, t, c)
        if ref is not None:
            ax.plot(ref, c, "--", lw=0.8, color=color)
    if coord == "r":
        t0, c0, u0 = samples[0]
        ok = np.isfinite(u0)
        # solid-body rotation with the free vortex's angular momentum: the inviscid end state
        omega = np.trapezoid(u0[ok] * c0[ok] ** 2, c0[ok]) / np.trapezoid(c0[ok] ** 3, c0[ok])
        ax.plot(omega * c0, c0, ":", color="k", label="solid body")
    title = f"{cfg['scene']['name']}, kernel {cfg['kernel']['name']}, walls {cfg['wall_model']['name']}"
    ax.set_title(title + f"\nstatus {metrics.get('status')}", fontsize=9)
    ax.set_xlabel("u_theta" if coord == "r" else "u")
    ax.set_ylabel(coord)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
