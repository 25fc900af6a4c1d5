"""Snapshots as a ParaView time series: VTU files that meshio reads back, and a .pvd with the times."""

from __future__ import annotations

from xml.etree import ElementTree as ET

import meshio
import numpy as np
import pytest
import yaml

from sphlab.cli import main

TINY = {
    "scene": {"name": "rayleigh", "length": 8.0, "height": 8.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 2,
               "correction": 1.6, "relax_steps": 2},
    "viscosity": {"name": "morris", "nu": 0.15},
    "kernel": {"name": "elliptic", "f": 0.6},
    "orientation": {"name": "velocity"},
    "run": {"t_end": 1.5, "sample_every": 0.25, "snapshots": 3, "figures": False},
}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("snap")
    cfg = tmp / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    assert main(["run", str(cfg), "--out", str(tmp / "out"), "--no-progress"]) == 0
    return tmp / "out" / "snapshots"


def _pvd(path):
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(path).iter("DataSet")]


def test_pvd_lists_the_sampled_times(run_dir):
    entries = _pvd(run_dir / "snapshots.pvd")
    times = [float(np.load(run_dir / f.replace(".vtu", ".npz"))["t"]) for _, f in entries]
    assert [t for t, _ in entries] == times
    # three snapshots evenly over t_end = 1.5 with dt = 0.25: 0.5, 1.0, 1.5 (not 0, 1, 2)
    assert times == pytest.approx([0.5, 1.0, 1.5])


def test_vtu_holds_every_particle_field_in_float64(run_dir):
    for _, name in _pvd(run_dir / "snapshots.pvd"):
        mesh, npz = meshio.read(run_dir / name), np.load(run_dir / name.replace(".vtu", ".npz"))
        d = mesh.point_data
        assert mesh.points.dtype == np.float64 and d["rho"].dtype == np.float64
        np.testing.assert_array_equal(mesh.points[:, 0], npz["x"])
        np.testing.assert_array_equal(mesh.points[:, 1], npz["y"])
        np.testing.assert_array_equal(d["velocity"][:, :2], np.column_stack([npz["vx"], npz["vy"]]))
        np.testing.assert_array_equal(d["normal"][:, :2], np.column_stack([npz["nx"], npz["ny"]]))
        for f in ("m", "rho", "theta"):
            np.testing.assert_array_equal(d[f], npz[f])
        for f in ("kind", "noslip"):  # flags stay integers
            assert d[f].dtype.kind == "i"
            np.testing.assert_array_equal(d[f], npz[f])
        g = np.column_stack([npz[k] for k in ("g00", "g01", "g10", "g11")])
        np.testing.assert_array_equal(d["kernel_tensor"], g)
        # the elliptic kernel's tensor really is anisotropic (a guard against all-zero columns)
        assert np.ptp(g[:, 0]) > 0 or abs(g[0, 0] - g[0, 3]) > 0.01
        assert set(npz["kind"]) == {0, 1} and npz["noslip"].any() and npz["m"].min() > 0
