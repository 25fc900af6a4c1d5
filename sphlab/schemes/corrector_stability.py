"""Linear stability of the density-homogenisation corrector on a particle lattice.

Displace the particles of an ideal lattice (spacings dx, dy, mass m = dx dy, summation density
rho0) by a small wave xi_a = xi exp(i k . r_a). To first order the summation density changes by
delta rho_a = i (xi . g) exp(i k . r_a), with the lattice sum

    g(k) = sum_b m grad W(r_b) sin(k . r_b)                 (over the lattice vectors r_b),

and the corrector of Eq. 4, dv_a = -C sum_b m (p_a + p_b) grad_a W_ab with p = delta rho / rho0^2,
becomes dv = -(C / rho0^2) g (g . xi). One iteration moves the tentative positions by dt dv, so
the part of the wave along g is multiplied by (1 - lambda), with

    lambda(k) = C dt |g(k)|^2 / rho0^2,

and N iterations by rho = (1 - lambda)^N. The time step then maps the position and velocity
amplitudes (xi, z = dt v) to xi' = rho (xi + z), z' = xi' - xi (the velocity is the corrected
one, and the next step starts from it): a matrix of trace 2 rho and determinant rho, whose
eigenvalues lie inside the unit circle exactly when -1/3 < rho < 1. So a mode is stable when

    0 < lambda < 2                  for even N,
    0 < lambda < 1 + 3^(-1/N)       for odd N (4/3 for N = 1),

and the corrector is linearly stable when the largest lambda over the Brillouin zone is: the
bound on C dt is lambda_crit(N) rho0^2 / max_k |g(k)|^2 (:func:`correction_bound`).

Long waves feel the corrector as a pressure: for k -> 0, g = A k with A = sum_b m grad W(r_b) r_b^T
(A = -rho0 I for a kernel that resolves the lattice), and a weakly damped wave turns by
sqrt(N lambda) per step, a sound speed c^2 = N C gamma / dt with gamma = |A k|^2 / (rho0 k)^2
along the wave's direction (1 for a well-resolved kernel, much less across the minor axis of a
flattened kernel that barely reaches the next particle layer). :func:`long_wave_gamma` gives
gamma along x and y, so that a corrector can be set to an effective Mach number U / c in the
kernel's weakest direction. The lattice is the scene's own, with the kernel's major axis along
x, as for rho0 (docs/decisions.md, "corrector strength").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def critical_lambda(n_iter: int) -> float:
    """The largest stable lambda = C dt |g|^2 / rho0^2 of one mode, for N corrector iterations."""
    return 2.0 if n_iter % 2 == 0 else 1.0 + 3.0 ** (-1.0 / n_iter)


@dataclass(frozen=True)
class LatticeResponse:
    """The corrector's linear response on a lattice (all |g|^2 divided by rho0^2)."""

    rho0: float  # summation density of the lattice
    g2_max: float  # max over the Brillouin zone of |g(k)|^2 / rho0^2
    k_max: tuple  # the wave vector where it is largest
    gamma_x: float  # long-wave |A k|^2 / (rho0 k)^2 for k along x (the major axis)
    gamma_y: float  # ... along y (the minor axis)


def _lattice(kernel, dx: float, dy: float):
    """Lattice vectors r_b (b != a) in the kernel's support, W and grad W at them."""
    a, b = kernel.axes()
    n = int(np.ceil(kernel.radius / min(dx, dy))) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    rx, ry = (i * dx).ravel(), (j * dy).ravel()
    keep = (rx != 0) | (ry != 0)
    rx, ry = rx[keep], ry[keep]
    u, v = rx / a, ry / b
    q = np.hypot(u, v)
    sd = kernel.sigma / (a * b)
    # the shape functions are called from Python on floats, never handed to compiled code
    w = np.array([kernel.shape(float(qq)) for qq in q]) * sd
    d = np.array([kernel.dshape(float(qq)) for qq in q]) * sd / q
    # grad W = sigma det G w'(q) G^T G r / q with G = diag(1/a, 1/b)
    return rx, ry, w, d * u / a, d * v / b, sd * kernel.shape(0.0)


def lattice_sum(kernel, dx: float, dy: float, kx: float, ky: float) -> np.ndarray:
    """g(k) = sum_b m grad W(r_b) sin(k . r_b) for one wave vector (not divided by rho0)."""
    rx, ry, _, gx, gy, _ = _lattice(kernel, dx, dy)
    s = np.sin(kx * rx + ky * ry) * dx * dy
    return np.array([s @ gx, s @ gy])


def lattice_response(kernel, dx: float, dy: float, nk: int = 129) -> LatticeResponse:
    """|g(k)|^2 / rho0^2 over a grid of the Brillouin zone [0, pi/dx] x [0, pi/dy], and the
    long-wave factors. |g|^2 is even in each component of k on a rectangular lattice, so the
    quarter zone holds every value."""
    rx, ry, w, gx, gy, w0 = _lattice(kernel, dx, dy)
    m = dx * dy
    rho0 = m * (w0 + w.sum())
    kx = np.linspace(0.0, np.pi / dx, nk)
    ky = np.linspace(0.0, np.pi / dy, nk)
    KX, KY = np.meshgrid(kx, ky, indexing="ij")
    s = np.sin(np.multiply.outer(KX, rx) + np.multiply.outer(KY, ry))
    g2 = ((m * (s @ gx)) ** 2 + (m * (s @ gy)) ** 2) / rho0 ** 2
    k = np.unravel_index(int(np.argmax(g2)), g2.shape)
    # A = sum_b m grad W(r_b) r_b^T: g = A k for long waves
    axx, axy = m * np.sum(gx * rx), m * np.sum(gx * ry)
    ayx, ayy = m * np.sum(gy * rx), m * np.sum(gy * ry)
    return LatticeResponse(rho0=float(rho0), g2_max=float(g2[k]),
                           k_max=(float(KX[k]), float(KY[k])),
                           gamma_x=float((axx ** 2 + ayx ** 2) / rho0 ** 2),
                           gamma_y=float((axy ** 2 + ayy ** 2) / rho0 ** 2))


def correction_bound(resp: LatticeResponse, n_iter: int, dt: float) -> float:
    """The largest linearly stable C for N iterations and time step dt."""
    return critical_lambda(n_iter) / (dt * resp.g2_max)


def correction_for_mach(resp: LatticeResponse, n_iter: int, dt: float, mach: float,
                        speed: float) -> float:
    """C for which long waves across the kernel's weakest direction travel at speed / mach:
    c^2 = N C gamma / dt, so C = dt (speed / mach)^2 / (N gamma_min)."""
    gamma = min(resp.gamma_x, resp.gamma_y)
    return dt * (speed / mach) ** 2 / (n_iter * gamma) if gamma > 0 else math.inf


def corrector_mach(resp: LatticeResponse, n_iter: int, dt: float, c: float, speed: float) -> float:
    """The effective Mach number speed / c of a corrector of strength C in its weakest direction."""
    gamma = min(resp.gamma_x, resp.gamma_y)
    c2 = n_iter * c * gamma / dt
    return speed / math.sqrt(c2) if c2 > 0 else math.inf
