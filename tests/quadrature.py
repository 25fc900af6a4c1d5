"""A midpoint rule for a kernel over the plane, shared by the kernel tests."""

import numba as nb

from sphlab.kernels.tensor import w_g


@nb.njit
def grid_integral(shape, sigma_det, g00, g01, g10, g11, half, d):
    """Midpoint sum of W(r; G) over cells of side d covering [-half, half]^2 (the last row and
    column may reach past half: choose half beyond the support, where W is zero)."""
    n = int(2.0 * half / d) + 1
    total = 0.0
    for i in range(n):
        rx = -half + (i + 0.5) * d
        for j in range(n):
            ry = -half + (j + 0.5) * d
            total += w_g(shape, sigma_det, rx, ry, g00, g01, g10, g11)
    return total * d * d
