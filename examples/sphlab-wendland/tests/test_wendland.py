"""The Wendland C2 plugin: sphlab's kernel checks, the closed form, and its registration."""

import math

import pytest

from sphlab.testing import check_kernel
from sphlab_wendland import WendlandC2Kernel, wendland_c2_dshape, wendland_c2_shape


def test_passes_the_checks_every_sphlab_kernel_must_pass():
    check_kernel(WendlandC2Kernel)  # normalisation, support, gradient, symmetry, compiled
    check_kernel(WendlandC2Kernel(WendlandC2Kernel.Params(h=1.3)), hs=(0.5, 2.0))


@pytest.mark.parametrize("q", [0.0, 0.25, 1.0, 1.5, 1.99])
def test_closed_form(q):
    """Against the polynomial multiplied out by hand, so a slip in the factored form shows:
    (1 - q/2)^4 (2q + 1) = 1 - 5/2 q^2 + 5/2 q^3 - 15/16 q^4 + 1/8 q^5."""
    # abs: the expanded form loses digits to cancellation near q = 2 (values ~1e-9 there)
    expanded = 1 - 2.5 * q**2 + 2.5 * q**3 - 0.9375 * q**4 + 0.125 * q**5
    assert wendland_c2_shape(q) == pytest.approx(expanded, rel=1e-12, abs=1e-13)
    d_expanded = -5 * q + 7.5 * q**2 - 3.75 * q**3 + 0.625 * q**4
    assert wendland_c2_dshape(q) == pytest.approx(d_expanded, rel=1e-12, abs=1e-13)
    assert wendland_c2_shape(2.0 + q) == 0.0 and wendland_c2_dshape(2.0 + q) == 0.0


def test_peak_value():
    assert WendlandC2Kernel.sigma * wendland_c2_shape(0.0) == pytest.approx(7 / (4 * math.pi))


def test_registered_through_its_entry_point():
    from sphlab.registry import registry

    entry = registry("kernel").entries.get("wendland_c2")
    assert entry is not None, "pip install -e examples/sphlab-wendland"
    assert entry.cls is WendlandC2Kernel
    assert entry.origin.startswith("sphlab-wendland 0.1.0")
