"""The example distribution's plugins, against sphlab's contract checks and the exact solution."""


import numpy as np
import pytest

from sphlab.config import load_config
from sphlab.run import assemble, simulate
from sphlab.scenes.base import RunRecord
from sphlab.state import State
from sphlab.testing import check_scene, check_wall_model
from sphlab_plate import PartialSlipWall, StoppedPlate
from sphlab_plate.scene import StoppedPlateParams, stopped_plate_profile
from sphlab_plate.walls import PartialSlipNumbers, PartialSlipParams, project_partial

# A small stopped-plate channel at a large viscosity, which the scheme's own numerical
# viscosity (~0.05 for the circular kernel at h = dx) barely changes.
RUN = {
    "scene": {"name": "stopped_plate", "length": 6.0, "height": 20.0, "t_stop": 8.0,
              "fit_from": 4.0},
    "scheme": {"name": "density_homogenization", "dt": 0.25, "iterations": 4,
               "bound_fraction": 0.22, "relax_steps": 20},
    "viscosity": {"name": "morris", "nu": 1.0},
    "run": {"t_end": 16.0, "sample_every": 2.0, "snapshots": 0, "figures": False},
}


def _config(tmp_path, **sections):
    import yaml

    path = tmp_path / "plate.yaml"
    path.write_text(yaml.safe_dump({**RUN, **sections}))
    return load_config(path)


def test_the_stopped_plate_passes_the_scene_checks():
    # walls cover their particles once with unit normals; measure keeps the conventions
    check_scene(StoppedPlate(StoppedPlateParams(length=6.0, height=12.0, t_stop=1.0,
                                                fit_from=1.0)))


@pytest.mark.parametrize("keep", [0.0, 0.5, 1.0])
def test_partial_slip_passes_the_wall_model_checks(keep):
    check_wall_model(PartialSlipWall(PartialSlipParams(keep=keep)))


def test_partial_slip_lies_between_normal_only_and_full():
    """keep scales the tangential part and leaves the normal part: (1, 2) against the normal
    (0, 1) keeps y = 2 and has x = keep."""
    for keep in (0.0, 0.3, 1.0):
        assert project_partial(1.0, 2.0, 0.0, 1.0, PartialSlipNumbers(keep)) == (keep, 2.0)
    numbers = PartialSlipWall(PartialSlipParams(keep=0.3)).compiled_params({})
    assert type(numbers) is PartialSlipNumbers and numbers.keep == 0.3


def test_the_plate_starts_and_stops(tmp_path):
    plugins = assemble(_config(tmp_path))
    st = State.from_plugins(plugins)
    (plate,) = [w for w in st.scene.walls if w.name == "bottom"]
    for (t0, t1), u in {(-0.25, 0.0): 0.0, (0.0, 0.25): 1.0, (7.75, 8.0): 1.0,
                        (8.0, 8.25): 0.0}.items():
        st.scene.set_walls(st, t0, t1)
        assert np.all(st.p.vx[plate.index] == u), (t0, t1)
        assert np.all(st.p.vx[st.nf:][~np.isin(np.arange(st.nf, len(st.p)),
                                                np.arange(len(st.p))[plate.index])] == 0.0)


def test_measure_reads_the_exact_profile_as_nu():
    scene = StoppedPlate(StoppedPlateParams(t_stop=40.0, height=40.0))
    y = np.arange(40) + 0.5
    samples = [(t, y, stopped_plate_profile(y, t, 0.2, 1.0, 40.0)) for t in range(0, 101, 10)]
    m = scene.measure(RunRecord(samples, 0.2))
    assert m["nu_eff_ratio"] == pytest.approx(1.0, abs=1e-4)
    assert m["fit_rms"] < 1e-6
    # a single erfc (the plate never stopped) is no profile of this flow at all
    erfc_only = [(t, y, stopped_plate_profile(y, t, 0.2, 1.0, 1e9)) for t, _, _ in samples]
    bad = scene.measure(RunRecord(erfc_only, 0.2))
    assert bad["nu_eff_ratio"] is None and "not diffusive" in bad["nu_eff_flag"]


def test_superposition_is_exact_at_the_wall():
    """u(0, t) is the plate's velocity: U before the stop, 0 after it."""
    assert stopped_plate_profile([0.0], 5.0, 0.3, 2.0, 10.0)[0] == 2.0
    assert stopped_plate_profile([0.0], 15.0, 0.3, 2.0, 10.0)[0] == 0.0
    # and far from the wall the fluid is still at rest
    assert abs(stopped_plate_profile([50.0], 15.0, 0.3, 2.0, 10.0)[0]) < 1e-12


def test_a_run_follows_the_exact_solution_through_the_stop(tmp_path):
    """At nu = 1 the run's profile after the stop (the layer's maximum now away from the
    wall) matches the superposition; the fitted nu is within the numerical viscosity."""
    res = simulate(_config(tmp_path))
    assert res.metrics["status"] == "ok", res.metrics["status_reason"]
    t, y, u = res.samples[-1]
    assert t == pytest.approx(16.0)
    exact = stopped_plate_profile(y, t, 1.0, 1.0, 8.0)
    assert exact.max() > 0.1 and np.argmax(exact) > 0  # a real profile, peaked off the wall
    assert exact[-1] < 0.01  # and the layer has not reached the slip lid
    assert float(np.sqrt(np.mean((u - exact) ** 2))) < 0.03
    assert res.metrics["nu_eff_ratio"] == pytest.approx(1.0, abs=0.15)


def test_partial_slip_runs_with_its_parameter(tmp_path):
    """keep = 0 is the paper's normal-only wall, bit for bit; keep = 1 is the full wall."""
    def final_u(wall):
        res = simulate(_config(tmp_path, wall_model=wall,
                               run={**RUN["run"], "t_end": 5.0}))
        return res.samples[-1][2]

    assert np.array_equal(final_u({"name": "partial_slip", "keep": 0.0}),
                          final_u({"name": "normal_only"}))
    assert np.array_equal(final_u({"name": "partial_slip", "keep": 1.0}),
                          final_u({"name": "full"}))
    assert not np.array_equal(final_u({"name": "partial_slip", "keep": 0.5}),
                              final_u({"name": "full"}))
