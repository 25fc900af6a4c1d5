"""The viscous operator's second moment (sphlab.diagnostics.operator_moment) against
independent references: a brute-force numpy sum of the operator's formula, the continuum
integral of each shipped operator by quadrature, and the exact nu_scheme_excess identity."""

import math

import numpy as np
import pytest
from scipy import integrate

from sphlab.config import load_config
from sphlab.diagnostics.operator_moment import particle_moments
from sphlab.particles import Particles
from sphlab.registry import registry
from sphlab.run import simulate
from sphlab.scenes.base import Scene
from sphlab.space import Domain
from sphlab.state import State
from sphlab.testing import _default_plugins

SIGMA = 10.0 / (7.0 * math.pi)  # M4's normalisation, written out here, not read from sphlab


def m4_dshape(q):
    return np.where(q < 1.0, -3.0 * q + 2.25 * q * q, np.where(q < 2.0, -0.75 * (2.0 - q) ** 2,
                                                                0.0))


class Lattice(Scene):
    """A doubly periodic square or hexagonal lattice (spacing d), unit density, m = cell area."""

    name = "lattice_test"

    def __init__(self, kind: str, n: int, d: float = 1.0, jitter: float = 0.0, seed: int = 0):
        super().__init__()
        self.kind, self.n, self.d, self.jitter, self.seed = kind, n, d, jitter, seed

    def build(self, kernel, rng):
        n, d = self.n, self.d
        i, j = (a.ravel().astype(float) for a in np.meshgrid(np.arange(n), np.arange(n)))
        if self.kind == "square":
            x, y, lx, ly = (i + 0.5) * d, (j + 0.5) * d, n * d, n * d
        else:
            dy = d * math.sqrt(3.0) / 2.0
            x, y, lx, ly = (i + 0.5 * (j % 2)) * d, (j + 0.5) * dy, n * d, n * dy
        area = lx * ly / x.size
        r = np.random.default_rng(self.seed)
        x = (x + self.jitter * d * r.uniform(-1, 1, x.size)) % lx
        y = (y + self.jitter * d * r.uniform(-1, 1, y.size)) % ly
        p = Particles.allocate(x.size)
        p.x[:], p.y[:], p.m[:], p.rho[:] = x, y, area, 1.0
        return p, x.size, Domain((0.0, 0.0), (lx, ly), (True, True))


def _state(kind, n, h, viscosity="morris", eta2=0.01, kernel=None, **scene):
    if kernel is None:
        kc = registry("kernel").get("m4")
        kernel = kc(kc.Params(h=h))
    vc = registry("viscosity").get(viscosity)
    sc = Lattice(kind, n, **scene)
    plugins = _default_plugins(scene=sc, kernel=kernel, viscosity=vc(vc.Params(nu=0.3, eta2=eta2)))
    return State.from_plugins(plugins, sc.build(kernel, None))


def continuum_isotropic(eta2: float) -> float:
    """M = -pi int_0^2h W'(r) r^4 / (r^2 + eta^2) dr for the M4 kernel at h = 1."""
    f = lambda r: SIGMA * m4_dshape(r) * r ** 4 / (r * r + eta2)  # noqa: E731
    return -math.pi * integrate.quad(f, 0.0, 2.0, points=[1.0], epsabs=1e-13)[0]


def continuum_symbol(kh: float, eta2: float) -> float:
    """The operator's moment on a Fourier mode of wavenumber K (h = 1): its symbol over -K^2,
    M(K) = -(4 pi / K^2) int W'(r) r^2 / (r^2 + eta^2) (1 - J0(K r)) dr, -> the quadratic's
    moment as K -> 0."""
    from scipy.special import j0

    f = lambda r: SIGMA * m4_dshape(r) * r * r / (r * r + eta2) * (1.0 - j0(kh * r))  # noqa: E731
    return -4.0 * math.pi / kh ** 2 * integrate.quad(f, 0.0, 2.0, points=[1.0],
                                                     epsabs=1e-14)[0]


def continuum(g, h2, eta2, s, transformed: bool) -> float:
    """-int C(r) (r . grad W) (r . s)^2 / (r^2 + eta^2) dA for W = sigma det G w(|G r|), with
    C = 1 (Morris) or h^2 |G r|^2 / |r|^2 (the transformed operator), over the kernel's ellipse."""
    g = np.asarray(g, float)
    sdet = SIGMA * abs(np.linalg.det(g))
    ginv = np.linalg.inv(g)

    def integrand(q, phi):  # r = G^-1 (q cos phi, q sin phi): dA = q dq dphi / det G
        r = ginv @ np.array([q * math.cos(phi), q * math.sin(phi)])
        r2 = r @ r
        rgrad = sdet * float(m4_dshape(q)) * q  # r . G^T G r / q * w'(q)
        c = h2 * q * q / r2 if transformed else 1.0
        return -c * rgrad * (r @ s) ** 2 / (r2 + eta2) * q / abs(np.linalg.det(g))

    return integrate.dblquad(integrand, 0.0, 2.0 * math.pi, 0.0, 2.0, epsabs=1e-10)[0]


def test_pass_equals_brute_force_sum_on_a_jittered_lattice():
    """Every particle's M_a against the Morris formula summed over all pairs in numpy."""
    st = _state("square", 12, 1.3, jitter=0.3, seed=4)
    got = particle_moments(st)
    x, y, m, rho = st.p.x, st.p.y, st.p.m, st.p.rho
    L = st.period
    rx = x[:, None] - x[None, :]
    ry = y[:, None] - y[None, :]
    rx -= L[0] * np.round(rx / L[0])
    ry -= L[1] * np.round(ry / L[1])
    h, eta2, r = 1.3, 0.01 * 1.3 ** 2, np.hypot(rx, ry)
    rdw = SIGMA / h ** 2 * m4_dshape(r / h) * r / h  # r . grad W
    k = m[None, :] * 2.0 / rho[None, :] * rdw / (r * r + eta2)
    np.fill_diagonal(k, 0.0)
    want = np.sum(k * (-0.5 * ry * ry), axis=1)  # per unit nu, shear along y, flow along x
    assert np.allclose(got, want, rtol=1e-11, atol=1e-13)


def test_isotropic_continuum_moment():
    """eta -> 0: the moment is the kernel's normalisation, 1; Morris's eta^2 = 0.01 h^2 costs
    1.35 %, and the bias grows with eta^2."""
    assert continuum_isotropic(0.0) == pytest.approx(1.0, abs=1e-10)
    m = continuum_isotropic(0.01)
    assert m == pytest.approx(0.9865, abs=1e-4)  # the quadrature, 0.9865
    assert continuum_isotropic(0.001) > 0.998 > m


@pytest.mark.parametrize("kind", ["square", "hex"])
@pytest.mark.parametrize("viscosity", ["morris", "transformed"])
def test_fine_lattice_reaches_the_continuum(kind, viscosity):
    """At h = 4 dx the discrete moment is the quadrature's (the lattice error is O((dx/h)^k))."""
    st = _state(kind, 36, 4.0, viscosity)
    assert particle_moments(st).mean() == pytest.approx(continuum_isotropic(0.01), abs=1e-3)


def test_lattice_moments_at_h_equal_dx():
    """The operator's own zero at the shipped resolution differs per lattice: above 1 on a
    square lattice, below it on a hexagonal one (docs/results.md quotes both)."""
    sq = particle_moments(_state("square", 16, 1.0)).mean()
    hx = particle_moments(_state("hex", 16, 1.0)).mean()
    assert sq == pytest.approx(1.0047, abs=2e-4)
    assert hx == pytest.approx(0.9871, abs=2e-4)


@pytest.mark.parametrize("shear_along_major", [True, False])
@pytest.mark.parametrize("viscosity", ["morris", "transformed"])
def test_elliptic_kernel_moment_against_quadrature(viscosity, shear_along_major):
    """The anisotropic case: an elliptic kernel (f = 0.6, h = 2 dx, axes along x and y) on a
    fine square lattice against the 2-D quadrature of the same operator."""
    kc = registry("kernel").get("elliptic")
    kernel = kc(kc.Params(f=0.6, h=3.0))
    st = _state("square", 40, 3.0, viscosity, kernel=kernel, d=0.5)
    g = np.array([[st.g[0][0], st.g[1][0]], [st.g[2][0], st.g[3][0]]])
    s = np.array([1.0, 0.0]) if shear_along_major else np.array([0.0, 1.0])
    want = continuum(g, 9.0, 0.01 * 9.0, s, viscosity == "transformed")
    p = st.p
    sx, sy = np.full(len(p), s[0]), np.full(len(p), s[1])
    out = np.zeros(st.nf)
    st.passes.moment_pass(st.kern, st.nl.rows, p.x, p.y, st.period, st.props, p.rho, st.nf,
                          st.wall_model.own_density, st.visc_prm, sx, sy, sy.copy(), sx.copy(),
                          out)
    assert out.mean() == pytest.approx(want, abs=2e-3)


QUIET = ["run.snapshots=0", "run.figures=false"]


def test_rayleigh_run_reports_the_moment_and_the_scheme_excess():
    cfg = load_config("configs/rayleigh.yaml", [*QUIET, "scene.length=8", "scene.height=16",
                                                "run.t_end=20", "run.sample_every=5"])
    res = simulate(cfg)
    met = res.metrics
    m, nu = met["operator_moment"], 0.15
    assert 0.9 < m < 1.1
    series = [r["operator_moment"] for r in res.timeseries]
    assert met["operator_moment"] == pytest.approx(np.mean(series), rel=1e-12)
    for est in ("nu_excess", "nu_flux_excess", "nu_delta_excess"):
        if met.get(est) is not None:
            scheme = met[est.replace("excess", "scheme_excess", 1)]
            assert scheme == pytest.approx(met[est] + (1.0 - m) * nu, rel=1e-12, abs=1e-15)
    planes = met["operator_moment_planes"]
    assert len(planes) == len(res.samples[-1][1])
    # the slip lid carries no shear stress: the operator's last plane has half a support,
    # and the fluid mean leaves it out
    assert planes[-1] < 0.75 and met["operator_moment_final"] > np.mean(planes)


def test_inviscid_run_has_no_moment():
    cfg = load_config("configs/uniform_channel.yaml", [*QUIET, "scene.length=8",
                                                       "run.t_end=2", "run.sample_every=1"])
    met = simulate(cfg).metrics
    assert "operator_moment" not in met and "nu_scheme_excess" not in met


def test_taylor_green_moment_along_the_mode():
    """The periodic box's moment along its own mode: on a square lattice at h = 4 dx the
    continuum value (k h small), at h = dx the lattice's, and the same in a moving frame."""
    from sphlab.diagnostics.operator_moment import moment

    def tg_state(h, n, frame=0.0, t=0.0):
        cfg = load_config("configs/taylor_green.yaml", [*QUIET, f"scene.length={n:g}",
                                                        "scene.start=lattice", "scene.jitter=0",
                                                        f"kernel.h={h:g}",
                                                        f"scene.frame_velocity={frame:g}"])
        from sphlab.run import assemble
        plugins = assemble(cfg)
        st = State.from_plugins(plugins, rng=np.random.default_rng(0))
        st.t = t
        return st

    # the mode's wave vectors (+-k, +-k): |K| = sqrt(2) 2 pi / L, in units of h = 4
    fine = moment(tg_state(4.0, 64))
    assert fine == pytest.approx(continuum_symbol(math.sqrt(2.0) * 2 * math.pi / 64 * 4.0,
                                                  0.01), abs=1e-3)
    assert continuum_symbol(1e-3, 0.01) == pytest.approx(continuum_isotropic(0.01), abs=1e-6)
    # h = dx: the square lattice's quadratic moment times the mode's finite-K factor
    at_dx = moment(tg_state(1.0, 40))
    kh = math.sqrt(2.0) * 2 * math.pi / 40
    factor = continuum_symbol(kh, 0.01) / continuum_isotropic(0.01)
    assert at_dx == pytest.approx(1.0047 * factor, abs=1e-3)
    # the same particles read in a frame that has moved by a quarter box: the same moment
    assert moment(tg_state(1.0, 40, frame=1.0, t=10.0)) == pytest.approx(at_dx, abs=2e-3)
