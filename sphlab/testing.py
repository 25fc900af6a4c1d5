"""The checks every plugin of a family must pass, for plugin authors' own test suites.

    from sphlab.testing import check_kernel

    def test_my_kernel():
        check_kernel(MyKernel)            # a class (default params) or an instance

Each check raises AssertionError with a message that names the plugin, the property and the
numbers, and returns None when the plugin passes. The references are independent of the
plugin's own claims: quadrature of the kernel as the engine evaluates it (through the tensor G
of :mod:`sphlab.kernels.tensor`), finite differences, exact symmetries, and the engine's
binding rules (:mod:`sphlab.specialize`: compiled functions must be module-level
``@numba.njit`` functions, or the engine refuses them).
"""

from __future__ import annotations

import inspect
import math

import numba as nb
import numpy as np
from pydantic import Field

from .errors import PluginError
from .kernels.tensor import grad_w_g, tensor_arrays, w_g
from .particles import Particles
from .registry import check_contract
from .scenes.base import Scene, SceneParams
from .space import Domain
from .specialize import binding

__all__ = ["check_kernel", "check_wall_model", "check_orientation", "check_scene",
           "check_scheme", "PeriodicBox"]


def _instance(plugin):
    return plugin() if isinstance(plugin, type) else plugin


def _label(plugin) -> str:
    cls = plugin if isinstance(plugin, type) else type(plugin)
    return f"{cls.family or 'plugin'} {cls.name!r} ({cls.__module__}.{cls.__qualname__})"


def _require(ok: bool, label: str, what: str) -> None:
    if not ok:
        raise AssertionError(f"{label}: {what}")


def _compiled(plugin, attr: str, label: str):
    """The plugin's compiled function ``attr``, checked against the engine's binding rules."""
    fn = getattr(plugin, attr, None)
    _require(fn is not None, label, f"has no {attr!r} function")
    try:
        binding(attr, fn)
    except PluginError as exc:
        raise AssertionError(f"{label}: {attr}: {exc}") from None
    return fn


# ---------------------------------------------------------------------------------------------
# Kernels


@nb.njit
def _radial(shape, q):
    out = np.empty(q.size)
    for i in range(q.size):
        out[i] = shape(q[i])
    return out


@nb.njit
def _field(shape, dshape, sdet, g00, g01, g10, g11, rx, ry):
    """W and grad W at displacements (rx, ry), as the engine's passes evaluate them."""
    w, gx, gy = np.empty(rx.size), np.empty(rx.size), np.empty(rx.size)
    for i in range(rx.size):
        w[i] = w_g(shape, sdet, rx[i], ry[i], g00, g01, g10, g11)
        gx[i], gy[i] = grad_w_g(dshape, sdet, rx[i], ry[i], g00, g01, g10, g11)
    return w, gx, gy


def _with_h(kernel, hs):
    """Copies of ``kernel`` at each smoothing length h (its other parameters kept)."""
    cls, base = type(kernel), kernel.params.model_dump()
    if "h" not in base:
        return [kernel]
    return [cls(cls.Params(**{**base, "h": float(h)})) for h in hs]


def check_kernel(kernel, hs=(0.6, 1.0, 1.7), angles_deg=(0.0, 30.0, 90.0, 137.0),
                 rtol: float = 1e-4) -> None:
    """Check a kernel: compiled functions, compact support, normalisation, gradient, symmetry.

    * ``shape`` and ``dshape`` are module-level numba dispatchers (the engine inlines them);
    * compact support: w(q) = w'(q) = 0 at and beyond q = ``support``, reached continuously;
    * normalisation: the 2-D integral of W(r) = sigma det(G) w(|G r|), as the engine evaluates
      it, is 1 to ``rtol`` (quadrature in polar coordinates, see :func:`_normalisation`) at
      each h in ``hs`` and, if the kernel's axes differ, at each orientation in ``angles_deg``;
    * ``dshape`` matches central finite differences of ``shape`` on (0, support), and grad W
      matches finite differences of W in the plane;
    * W(-r) = W(r) and grad W(-r) = -grad W(r).
    """
    k0 = _instance(kernel)
    label = _label(kernel)
    shape, dshape = _compiled(k0, "shape", label), _compiled(k0, "dshape", label)
    s, sigma = float(k0.support), float(k0.sigma)
    _require(math.isfinite(s) and s > 0, label, f"support must be a positive number, got {s!r}")
    _require(math.isfinite(sigma) and sigma > 0, label, f"sigma must be positive, got {sigma!r}")
    w0 = float(shape(0.0))
    _require(math.isfinite(w0) and w0 > 0, label, f"shape(0) must be positive, got {w0!r}")
    _check_support(shape, dshape, s, label)
    _check_dshape(shape, dshape, s, w0, label)
    for k in _with_h(k0, hs):
        a, b = (float(v) for v in k.axes())
        _require(a > 0 and b > 0 and math.isfinite(a * b), label,
                 f"axes() must be two positive scales, got ({a!r}, {b!r})")
        for deg in (angles_deg if a != b else (0.0,)):
            where = f"h = {k.params.h:g}, axes ({a:g}, {b:g}), orientation {deg:g} deg"
            g = [float(c[0]) for c in tensor_arrays(np.array([math.radians(deg)]), a, b)]
            _check_plane(shape, dshape, sigma / (a * b), g, s, rtol, f"{label} at {where}")


def _check_support(shape, dshape, s, label) -> None:
    q = s * np.concatenate([np.linspace(1.0, 3.0, 201), [10.0, 1e3]])
    w, dw = _radial(shape, q), _radial(dshape, q)
    bad = np.flatnonzero((w != 0) | (dw != 0))
    if bad.size:
        i = bad[0]
        raise AssertionError(f"{label}: compact support: at q = {q[i]:g} >= support {s:g}, "
                             f"w = {w[i]:g} and dw/dq = {dw[i]:g}; both must be 0")
    # ... and reached continuously: a jump at the edge is a jump in the force as pairs separate.
    edge = float(_radial(shape, np.array([s * (1 - 1e-7)]))[0])
    w0 = float(shape(0.0))
    _require(abs(edge) <= 1e-6 * w0, label,
             f"w(q) jumps to 0 at the support: w({s:g} (1 - 1e-7)) = {edge:.3g}, "
             f"{abs(edge) / w0:.2g} of w(0)")


def _check_dshape(shape, dshape, s, w0, label) -> None:
    # Points off any round-number breakpoint, so no difference straddles a kink by accident.
    q = s * (np.arange(1, 300) + 0.3183) / 300.0
    eps = 1e-6 * s
    fd = (_radial(shape, q + eps) - _radial(shape, q - eps)) / (2 * eps)
    dw = _radial(dshape, q)
    err = np.abs(dw - fd)
    tol = 1e-5 * max(np.max(np.abs(fd)), w0 / s)
    i = int(np.argmax(err))
    _require(err[i] <= tol, label,
             f"dshape(q) disagrees with finite differences of shape at q = {q[i]:.6g}: "
             f"dshape = {dw[i]:.8g}, (w(q+e) - w(q-e)) / 2e = {fd[i]:.8g} (tolerance {tol:.2g})")


def _normalisation(shape, dshape, sdet, g, s, n_radial=96, per_ratio=32) -> float:
    """The integral of W over the plane in polar coordinates about r = 0: along each direction
    e, Gauss-Legendre on [0, s / |G e|] (where |G r| reaches the support s), and the periodic
    midpoint rule in angle, with more angles the thinner the ellipse (its peak narrows as b/a)."""
    stretch = _stretch(g)
    n_phi = per_ratio * min(max(int(math.ceil(stretch)), 1), 4000)
    phi = 2 * np.pi * (np.arange(n_phi) + 0.5) / n_phi
    ex, ey = np.cos(phi), np.sin(phi)
    rmax = s / np.hypot(g[0] * ex + g[1] * ey, g[2] * ex + g[3] * ey)
    x, wt = np.polynomial.legendre.leggauss(n_radial)
    rho = rmax[:, None] * (x[None, :] + 1) / 2
    w, _, _ = _field(shape, dshape, sdet, *g, (rho * ex[:, None]).ravel(),
                     (rho * ey[:, None]).ravel())
    weights = wt[None, :] * rmax[:, None] / 2 * rho * (2 * np.pi / n_phi)
    return float(np.sum(w.reshape(rho.shape) * weights))


def _stretch(g) -> float:
    """Ratio of the kernel's long to short axis, from the singular values of G."""
    sv = np.linalg.svd(np.array([[g[0], g[1]], [g[2], g[3]]]), compute_uv=False)
    return float(sv[0] / sv[1])


def _check_plane(shape, dshape, sdet, g, s, rtol, label) -> None:
    """Normalisation, 2-D gradient and symmetry of W through one tensor G."""
    total = _normalisation(shape, dshape, sdet, g, s)
    _require(abs(total - 1.0) <= rtol, label,
             f"normalisation: the integral of sigma det(G) w(|G r|) over the plane is "
             f"{total:.8g}, not 1 (tolerance {rtol:g}); check sigma and the shape")
    # Points spread over the support (u uniform in the disc |u| < s, r = G^-1 u), and their mirrors.
    rng = np.random.default_rng(0)
    q, phi = s * np.sqrt(rng.uniform(1e-4, 1.0, 64)), rng.uniform(0, 2 * np.pi, 64)
    ginv = np.linalg.inv(np.array([[g[0], g[1]], [g[2], g[3]]]))
    rx, ry = ginv @ np.array([q * np.cos(phi), q * np.sin(phi)])
    w, gx, gy = _field(shape, dshape, sdet, *g, rx, ry)
    wm, gxm, gym = _field(shape, dshape, sdet, *g, -rx, -ry)
    gscale = max(float(np.max(np.hypot(gx, gy))), 1e-300)
    _require(np.allclose(wm, w, rtol=1e-12, atol=1e-14 * np.max(np.abs(w))), label,
             "symmetry: W(-r) differs from W(r)")
    _require(np.allclose(gxm, -gx, rtol=1e-12, atol=1e-14 * gscale)
             and np.allclose(gym, -gy, rtol=1e-12, atol=1e-14 * gscale), label,
             "antisymmetry: grad W(-r) differs from -grad W(r)")
    eps = 1e-6 * s * np.linalg.svd(ginv, compute_uv=False)[-1]  # 1e-6 of the short semi-axis

    def at(dx, dy):
        return _field(shape, dshape, sdet, *g, rx + dx, ry + dy)[0]

    fx, fy = (at(eps, 0) - at(-eps, 0)) / (2 * eps), (at(0, eps) - at(0, -eps)) / (2 * eps)
    err = np.hypot(gx - fx, gy - fy)
    tol = 1e-5 * gscale
    i = int(np.argmax(err))
    _require(err[i] <= tol, label,
             f"grad W at r = ({rx[i]:.4g}, {ry[i]:.4g}) is ({gx[i]:.6g}, {gy[i]:.6g}), finite "
             f"differences give ({fx[i]:.6g}, {fy[i]:.6g}) (tolerance {tol:.2g})")


# ---------------------------------------------------------------------------------------------
# Wall models


def _default_plugins(**given) -> dict:
    """Every family's default plugin with default parameters, overridden by ``given``."""
    from .registry import registries

    defaults = {"scene": "rayleigh", "scheme": "density_homogenization", "kernel": "m4",
                "wall_model": "normal_only", "viscosity": "morris", "orientation": "fixed"}
    regs = registries()
    return {fam: regs[fam].get(name)() for fam, name in defaults.items()} | given


def check_wall_model(wall_model, n: int = 200, seed: int = 0) -> None:
    """Check a wall model's ``project(cx, cy, nx, ny, prm) -> (px, py)`` on random vectors and
    normals, with ``prm`` its :meth:`compiled_params` (beside the default plugins).

    * ``project`` is a module-level numba dispatcher returning two finite floats;
    * the wall-normal part is kept, p . n = c . n (it keeps the fluid out of the wall);
    * the tangential part is not amplified, |p . t| <= |c . t| (a wall adds no drive);
    * no direction in space is special: project(R c, R n) = R project(c, n) for rotations R;
    * its parameters include the family's own (``no_slip``, ``wall_density``: its ``Params``
      derives from :class:`sphlab.walls.WallParams`), which the schemes read.
    """
    from .registry import compiled_floats
    from .walls import WallParams

    wm = _instance(wall_model)
    label = _label(wall_model)
    _require(isinstance(wm.params, WallParams), label,
             f"its Params ({type(wm.params).__name__}) must derive from sphlab.walls.WallParams, "
             f"whose no_slip and wall_density every scheme reads")
    project = _compiled(wm, "project", label)
    args = list(inspect.signature(project.py_func).parameters)
    _require(len(args) == 5, label, f"project must take (cx, cy, nx, ny, prm), not ({', '.join(args)})"
             f": prm is the tuple of its compiled_params() (sphlab >= 0.4)")
    prm = compiled_floats(wm.compiled_params(_default_plugins(wall_model=wm)))
    rng = np.random.default_rng(seed)
    for _ in range(n):
        cx, cy = rng.normal(size=2) * 10.0 ** rng.uniform(-3, 3)
        a, turn = rng.uniform(0, 2 * np.pi, 2)
        nx, ny = math.cos(a), math.sin(a)
        out = project(cx, cy, nx, ny, prm)
        _require(len(out) == 2, label, f"project must return (px, py), got {out!r}")
        px, py = float(out[0]), float(out[1])
        case = f"project({cx:.4g}, {cy:.4g}, {nx:.4g}, {ny:.4g}) = ({px:.6g}, {py:.6g})"
        _require(math.isfinite(px) and math.isfinite(py), label, f"{case} is not finite")
        size = math.hypot(cx, cy)
        cn, pn = cx * nx + cy * ny, px * nx + py * ny
        ct, pt = -cx * ny + cy * nx, -px * ny + py * nx
        _require(abs(pn - cn) <= 1e-12 * size, label,
                 f"{case}: the wall-normal part changed from {cn:.8g} to {pn:.8g}")
        _require(abs(pt) <= abs(ct) + 1e-12 * size, label,
                 f"{case}: the tangential part grew from {ct:.8g} to {pt:.8g}")
        c, s = math.cos(turn), math.sin(turn)
        qx, qy = project(c * cx - s * cy, s * cx + c * cy, c * nx - s * ny, s * nx + c * ny,
                         prm)
        _require(math.hypot(qx - (c * px - s * py), qy - (s * px + c * py)) <= 1e-12 * size,
                 label, f"{case}: not rotation-equivariant (turned by {turn:.4g} rad, the "
                        f"result is ({qx:.6g}, {qy:.6g}) instead of the turned one)")


# ---------------------------------------------------------------------------------------------
# Orientation strategies


def _small_state(seed: int):
    """A small Rayleigh channel (no-slip and slip walls) with an elliptic kernel and a random
    velocity field: the setting an orientation strategy is run in."""
    from .registry import registry
    from .state import State

    scene_cls = registry("scene").get("rayleigh")
    scene = scene_cls(scene_cls.Params(length=8.0, height=8.0))
    kcls = registry("kernel").get("elliptic")
    kernel = kcls(kcls.Params(f=0.5))
    rng = np.random.default_rng(seed)
    p, nf, domain = scene.build(kernel, rng)
    p.vx[:nf] = 0.1 * p.y[:nf] + rng.normal(0, 0.05, nf)
    p.vy[:nf] = rng.normal(0, 0.05, nf)
    p.vx[nf:] = 1.0 * p.noslip[nf:]
    plugins = _default_plugins(scene=scene, kernel=kernel, viscosity=registry("viscosity").get("none")())
    return nf, State.from_plugins(plugins, (p, nf, domain))


def check_orientation(orientation, seed: int = 0, sign_symmetric: bool = True) -> None:
    """Check an orientation strategy's ``update(state)`` in a small sheared channel.

    * it sets ``theta`` of the fluid particles to finite angles and changes nothing else (not
      the wall particles' theta, not positions, velocities, densities or masses);
    * it is deterministic: the same state gives the same angles;
    * with ``sign_symmetric``, v -> -v gives the same axes mod pi (an ellipse's axis has no
      sign); pass False for a strategy that is meant to see the flow's sign.
    """
    strategy = _instance(orientation)
    label = _label(orientation)
    nf, st = _small_state(seed)
    st.orientation = strategy
    p = st.p
    before = {k: v.copy() for k, v in p.arrays().items()}
    strategy.update(st)
    theta = p.theta.copy()
    bad = int(np.count_nonzero(~np.isfinite(theta[:nf])))
    _require(bad == 0, label, f"update left {bad} fluid angles non-finite")
    for key, old in before.items():
        new = p.arrays()[key]
        changed = new[nf:] if key == "theta" else new
        ref = old[nf:] if key == "theta" else old
        _require(np.array_equal(changed, ref), label,
                 f"update changed {'the wall particles theta' if key == 'theta' else key}")
    p.theta[:] = before["theta"]
    strategy.update(st)
    _require(np.array_equal(p.theta, theta), label, "update is not deterministic")
    if sign_symmetric:
        p.theta[:] = before["theta"]
        p.vx[:], p.vy[:] = -before["vx"], -before["vy"]
        strategy.update(st)
        gap = np.abs(np.sin(p.theta[:nf] - theta[:nf]))
        i = int(np.argmax(gap))
        _require(gap[i] <= 1e-9, label,
                 f"v -> -v turns particle {i}'s axis from {theta[i]:.6g} to {p.theta[i]:.6g} rad "
                 f"(an axis has no sign; pass sign_symmetric=False if that is intended)")
        p.vx[:], p.vy[:] = before["vx"], before["vy"]


# ---------------------------------------------------------------------------------------------
# Scenes


def _walls_problems(scene, p, nf: int) -> list[str]:
    """What is wrong with a built scene's particle layout and walls (empty: nothing)."""
    n = len(p)
    out = []
    if not (0 < nf <= n):
        return [f"build returned {nf} fluid particles of {n}"]
    kinds = np.asarray(p.kind)
    if np.any(kinds[:nf] != 0) or np.any(kinds[nf:] == 0):
        out.append("fluid particles must come first (kind 0), wall particles after (kind != 0)")
    if not all(np.all(np.isfinite(a)) for a in (p.x, p.y, p.m)) or np.any(p.m <= 0):
        out.append("positions and masses must be finite, masses positive")
    cover = np.zeros(n, dtype=int)
    for wall in scene.walls:
        idx = np.arange(n)[wall.index]
        if idx.size and idx.min() < nf:
            out.append(f"wall {wall.name!r} covers fluid particles (its slice starts at "
                       f"{idx.min()}, the fluid ends at {nf})")
        cover[idx] += 1
        if idx.size and np.any(p.noslip[idx] != wall.noslip):
            out.append(f"wall {wall.name!r}: p.noslip of its particles is not its noslip "
                       f"({wall.noslip})")
    twice, never = np.flatnonzero(cover[nf:] > 1) + nf, np.flatnonzero(cover[nf:] == 0) + nf
    if twice.size:
        out.append(f"{twice.size} wall particles belong to two walls (first: {twice[0]})")
    if never.size:
        out.append(f"{never.size} wall particles belong to no wall (first: {never[0]}): "
                   f"Scene.set_walls would leave them at rest")
    norm = np.hypot(p.nx[nf:], p.ny[nf:])
    bad = np.flatnonzero(np.abs(norm - 1.0) > 1e-9)
    if bad.size:
        out.append(f"{bad.size} wall particles have no unit normal (first: {bad[0] + nf}, "
                   f"|n| = {norm[bad[0]]:.6g})")
    return out


def _measure_problems(metrics: dict, nu: float) -> list[str]:
    """What in a scene's measures breaks the conventions of docs/plugins.md."""
    out = []
    for key, value in metrics.items():
        if key == "warnings":
            if not (isinstance(value, list) and all(isinstance(w, str) for w in value)):
                out.append(f"'warnings' must be a list of strings, not {value!r}")
            continue
        if value is None:
            own = {key, key.replace("_ratio", ""), key.replace("_excess", ""),
                   key.replace("nu_excess", "nu_eff")}
            if key.startswith("nu_") and not any(f"{k}_flag" in metrics for k in own):
                out.append(f"{key!r} is None without a {key.replace('_ratio', '')}_flag saying why")
            continue
        if isinstance(value, (bool, str)):
            continue
        if not isinstance(value, (int, float, np.integer, np.floating)):
            out.append(f"{key!r} is a {type(value).__name__}; measures are numbers, strings, "
                       f"None with a flag, or the warnings list")
        elif not math.isfinite(float(value)):
            out.append(f"{key!r} is {value}: a number the run cannot give is None with a "
                       f"{key}_flag")
    for key, value in metrics.items():
        head, sep, tail = key.partition("_ratio")
        if not (key.startswith("nu_") and sep) or not isinstance(value, float):
            continue
        if head + tail not in metrics and head not in metrics:
            out.append(f"{key!r} has no estimate {head!r} beside it")
        # a suffix without its own estimate names a variant (nu_flux_ratio_inner): no equality
        estimate = metrics.get(head + tail)
        if nu > 0 and isinstance(estimate, float) and abs(value - estimate / nu) > 1e-9 * max(
                1.0, abs(value)):
            out.append(f"{key!r} = {value:.8g} is not {head + tail} / nu = {estimate / nu:.8g}")
    return out


def check_scene(scene, kernel=None, steps: int = 40, nu: float = 0.1, seed: int = 0) -> None:
    """Check a scene (its class with default parameters, or an instance) as sphlab runs it.

    * ``build`` puts the fluid first, the walls after, with finite positions and positive
      masses; its :class:`~sphlab.scenes.base.Wall` slices cover every wall particle exactly
      once, with ``p.noslip`` equal to the wall's, and every wall particle has a unit normal;
    * a short run (the paper's scheme with its defaults, Morris viscosity ``nu``, ``steps``
      steps sampled four times, seeded) ends ``ok``, and ``measure`` keeps the conventions
      of docs/plugins.md: plain numbers or strings, finite, a ``nu_*`` None with a flag (its
      own ``<key>_flag`` or its estimate's: ``_ratio``, ``_excess`` dropped), ``warnings`` a
      list of strings, every ``nu_<estimator>_ratio`` beside its estimate and equal to it
      over nu. (``decoupled`` passes too: a few steps may not couple a flow to its nu.)
    """
    from .config import validate
    from .registry import registry
    from .run import simulate

    sc = _instance(scene)
    label = _label(scene)
    kern = _instance(kernel) if kernel is not None else registry("kernel").get("m4")()
    p, nf, _ = sc.build(kern, np.random.default_rng(seed))
    problems = _walls_problems(sc, p, nf)
    _require(not problems, label, "; ".join(problems))
    visc = registry("viscosity").get("morris")
    plugins = _default_plugins(scene=sc, kernel=kern, viscosity=visc(visc.Params(nu=nu)))
    problems = sc.check(plugins)
    _require(not problems, label, "check against the default plugins: " + "; ".join(problems))
    t_end = steps * plugins["scheme"].dt
    cfg = validate({"scene": {"name": "rayleigh"}, "seed": seed,  # its plugins: ``plugins``
                    "run": {"t_end": t_end, "sample_every": t_end / 4, "snapshots": 0,
                            "figures": False}}, source=f"check_scene({sc.name})")
    res = simulate(cfg, plugins=plugins)
    m = res.metrics
    _require(m["status"] in ("ok", "decoupled"), label,
             f"a {steps}-step run ended {m['status']}: {m['status_reason']}")
    _require(bool(set(res.measures) - {"warnings"}), label,
             "measure returned nothing from a run with samples")
    problems = _measure_problems(res.measures, nu)
    _require(not problems, label, "measure: " + "; ".join(problems))


# ---------------------------------------------------------------------------------------------
# Schemes


class PeriodicBoxParams(SceneParams):
    n: int = Field(16, ge=6, description="particles per side (spacing dx)")
    speed: float = Field(0.1, ge=0, description="std of the random initial velocity")


class PeriodicBox(Scene):
    """A doubly periodic box of n x n fluid particles on a lattice of spacing dx displaced by
    ``jitter``, with random velocities of std ``speed``, and no walls: where a scheme's pair
    terms alone act (not installed as a scene; for :func:`check_scheme`)."""

    name = "periodic_box"
    Params = PeriodicBoxParams

    def build(self, kernel, rng):
        prm = self.params
        n, dx, nn = prm.n, prm.dx, prm.n * prm.n
        g = (np.arange(n) + 0.5) * dx
        X, Y = np.meshgrid(g, g, indexing="ij")
        p = Particles.allocate(nn)
        p.x[:] = (X.ravel() + rng.uniform(-prm.jitter, prm.jitter, nn) * dx) % (n * dx)
        p.y[:] = (Y.ravel() + rng.uniform(-prm.jitter, prm.jitter, nn) * dx) % (n * dx)
        p.vx[:] = rng.normal(0, prm.speed, nn)
        p.vy[:] = rng.normal(0, prm.speed, nn)
        p.m[:], p.rho[:] = dx * dx, 1.0  # unit density at any spacing
        self.walls = ()
        return p, nn, Domain((0.0, 0.0), (n * dx, n * dx), (True, True))

    def reference_speed(self) -> float:
        return max(4.0 * self.params.speed, 1e-3)


def _box_run(scheme, box, steps: int, nu: float, seed: int):
    """(state, momentum before, after, sum m|v| after, velocities before) of ``steps`` steps
    of ``scheme`` in ``box`` with Morris viscosity ``nu``."""
    from .registry import registry
    from .state import State

    visc = registry("viscosity").get("morris")
    plugins = _default_plugins(scene=box, scheme=scheme, viscosity=visc(visc.Params(nu=nu)))
    problems = [line for plugin in plugins.values() for line in plugin.check(plugins)]
    if problems:
        raise AssertionError(f"{_label(scheme)}: in the periodic box: " + "; ".join(problems))
    st = State.from_plugins(plugins, rng=np.random.default_rng(seed))
    scheme.prepare(st)
    p, nf = st.p, st.nf
    m = p.m[:nf]
    v0 = np.concatenate([p.vx[:nf], p.vy[:nf]])
    before = np.array([np.sum(m * p.vx[:nf]), np.sum(m * p.vy[:nf])])
    for _ in range(steps):
        scheme.step(st)
    after = np.array([np.sum(m * p.vx[:nf]), np.sum(m * p.vy[:nf])])
    return st, before, after, float(np.sum(m * np.hypot(p.vx[:nf], p.vy[:nf]))), v0


def check_scheme(scheme, steps: int = 40, nu: float = 0.1, seed: int = 0,
                 conserves_momentum: bool = True) -> None:
    """Check a scheme (its class with default parameters, or an instance) in a periodic box
    without walls (:class:`PeriodicBox`, M4 at h = dx, Morris viscosity ``nu``).

    * from a jittered lattice with random velocities, ``steps`` steps keep every position and
      velocity finite and change the velocities (the test is not vacuous);
    * with ``conserves_momentum`` (pass False for a scheme with one-sided terms, and say why in
      its docs) linear momentum changes by round-off only: 1e-12 of sum m |v|;
    * the same seed gives the same bits (no unseeded randomness, no racing reductions);
    * a square lattice at rest stays at rest: every speed under 1e-10 after ``steps`` steps
      (by symmetry every pair sum of a perfect lattice is zero);
    * and first, the class fits the plugin contract as loading it would check
      (:func:`sphlab.registry.check_contract`: its hooks' arguments, Params on SchemeParams).
    """
    cls = scheme if isinstance(scheme, type) else type(scheme)
    label = _label(scheme)
    try:
        check_contract(cls, label)
    except PluginError as exc:
        raise AssertionError(str(exc)) from None
    fresh = lambda: cls(_instance(scheme).params)  # noqa: E731 (a scheme keeps state)
    st, before, after, scale, v0 = _box_run(fresh(), PeriodicBox(), steps, nu, seed)
    p, nf = st.p, st.nf
    finite = all(np.all(np.isfinite(a[:nf])) for a in (p.x, p.y, p.vx, p.vy))
    _require(finite, label, f"positions or velocities not finite after {steps} steps")
    moved = float(np.max(np.abs(np.concatenate([p.vx[:nf], p.vy[:nf]]) - v0)))
    _require(moved > 1e-6, label, f"{steps} steps changed no velocity by more than {moved:.3g}")
    if conserves_momentum:
        drift = np.abs(after - before)
        _require(np.all(drift <= 1e-12 * scale), label,
                 f"linear momentum changed by ({drift[0]:.3g}, {drift[1]:.3g}) in {steps} steps, "
                 f"over 1e-12 of sum m|v| = {scale:.4g} (pass conserves_momentum=False for a "
                 f"scheme with one-sided terms)")
    again = _box_run(fresh(), PeriodicBox(), steps, nu, seed)[0]
    same = all(np.array_equal(getattr(again.p, k), getattr(p, k)) for k in ("x", "y", "vx", "vy"))
    _require(same, label, "two runs from the same seed differ")
    rest = PeriodicBox(PeriodicBox.Params(jitter=0.0, speed=0.0))
    st = _box_run(fresh(), rest, steps, nu, seed)[0]
    vmax = float(np.max(np.hypot(st.p.vx[:st.nf], st.p.vy[:st.nf])))
    _require(vmax < 1e-10, label, f"a square lattice at rest reached speed {vmax:.3g} in {steps} "
             f"steps (by symmetry its pair sums are zero)")
