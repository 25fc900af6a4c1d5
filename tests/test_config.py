"""Configs: typed validation against the registered plugins, and errors a user can act on.

Every test runs against the fake plugin set of conftest.py (``fake_registries``), so it does not
depend on which scenes and schemes are installed. The expected messages are written out here:
file, key path, YAML line, the bad value, the nearest valid key or plugin.
"""

from __future__ import annotations

import re
import textwrap

import pytest
import yaml

from sphlab import config
from sphlab.config import apply_overrides, config_model, dump_yaml, load_config, load_yaml, validate
from sphlab.errors import UserError

from conftest import FakeChannel, FakeDensityHomogenization, FakeMorris
from sphlab.kernels.m4 import M4Kernel

pytestmark = pytest.mark.usefixtures("fake_registries")

GOOD = """\
scene:
  name: channel
  width: 20
kernel: m4
"""


def write(tmp_path, text, name="run.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def problems(path, overrides=()):
    with pytest.raises(UserError) as exc:
        load_config(path, list(overrides))
    for line in exc.value.problems:
        assert "\n" not in line
    return exc.value.problems


# ---------------------------------------------------------------------------------------------
# Valid configs


def test_good_config_takes_the_defaults(tmp_path):
    cfg = load_config(write(tmp_path, GOOD))
    assert cfg.scene.name == "channel" and cfg.scene.width == 20.0 and cfg.scene.nx == 20
    assert cfg.scene.walls.rows == 3
    assert cfg.kernel.name == "m4" and cfg.kernel.h == 1.0
    for family, default in config.SECTION_DEFAULTS.items():
        if default is not None:
            assert getattr(cfg, family).name == default
    assert cfg.scheme.C == 1.0 and cfg.scheme.iterations == 1
    assert cfg.seed == 0 and cfg.run.snapshots == 3


def test_bare_name_is_shorthand(tmp_path):
    cfg = load_config(write(tmp_path, "scene: annulus\nkernel: elliptic_m4\nviscosity: morris\n"))
    assert (cfg.scene.name, cfg.scene.r_inner) == ("annulus", 26.0)
    assert (cfg.kernel.name, cfg.kernel.f) == ("elliptic_m4", 0.0)
    assert (cfg.viscosity.name, cfg.viscosity.nu) == ("morris", 0.15)


def test_registry_creates_the_plugin(tmp_path, fake_registries):
    cfg = load_config(write(tmp_path, GOOD + "scheme:\n  name: density_homogenization\n  C: 2.5\n"))
    scheme = fake_registries["scheme"].create(cfg.scheme)
    assert isinstance(scheme, FakeDensityHomogenization)
    assert scheme.params.C == 2.5
    kernel = fake_registries["kernel"].create(cfg.kernel)
    assert isinstance(kernel, M4Kernel) and kernel.params.h == 1.0


def test_dump_yaml_round_trips(tmp_path):
    cfg = load_config(write(tmp_path, GOOD + "seed: 5\nrun:\n  t_end: 12.5\n"))
    text = dump_yaml(cfg)
    again = validate(yaml.safe_load(text))
    assert again == cfg
    assert yaml.safe_load(text)["kernel"] == {"h": 1.0, "name": "m4"}


def test_validate_does_not_mutate_its_input():
    data = {"scene": "channel", "kernel": {"name": "m4", "h": 1.5}}
    before = repr(data)
    validate(data)
    assert repr(data) == before


# ---------------------------------------------------------------------------------------------
# One line per problem, with the place


MISSPELT = [
    # (yaml, key path, line, nearest valid key)
    ("scene:\n  name: channel\n  widht: 20\n", "scene.widht", 3, "width"),
    (GOOD + "kernel2: m4\n", "kernel2", 5, "kernel"),
    ("seeed: 3\nscene: channel\n", "seeed", 1, "seed"),
    ("scene: channel\nkernel:\n  name: m4\n  hh: 1.2\n", "kernel.hh", 4, "h"),
    ("scene: channel\nkernel:\n  name: elliptic_m4\n  ff: 0.3\n", "kernel.ff", 4, "f"),
    # orientation has a single plugin: no tagged union, the section model is the plugin's own
    ("scene: channel\norientation:\n  name: fixed\n  thetaa: 0.3\n", "orientation.thetaa", 4,
     "theta"),
    ("scene: channel\nrun:\n  t_edn: 3\n", "run.t_edn", 3, "t_end"),
    ("scene:\n  name: channel\n  walls:\n    rowz: 2\n", "scene.walls.rowz", 4, "rows"),
]


@pytest.mark.parametrize("text,key,line,nearest", MISSPELT, ids=[m[1] for m in MISSPELT])
def test_misspelt_key(tmp_path, text, key, line, nearest):
    path = write(tmp_path, text)
    (msg,) = problems(path)
    assert msg.startswith(f"{path}:{line}: {key}: unknown key")
    assert f"did you mean {nearest!r}?" in msg


def test_misspelt_key_in_a_nested_run_model(tmp_path):
    """run's nested models (e.g. the stability monitor) are walked like plugin params."""
    nested = [k for k, f in config.RunParams.model_fields.items()
              if isinstance(f.annotation, type) and issubclass(f.annotation, config.BaseModel)]
    if not nested:
        pytest.skip("RunParams has no nested model")
    sub = nested[0]
    field = next(iter(config.RunParams.model_fields[sub].annotation.model_fields))
    path = write(tmp_path, f"scene: channel\nrun:\n  {sub}:\n    {field}x: 1\n")
    (msg,) = problems(path)
    assert msg.startswith(f"{path}:4: run.{sub}.{field}x: unknown key; did you mean {field!r}?")


UNKNOWN_PLUGIN = [
    # (yaml, family, given, nearest first, line)
    ("scene:\n  name: chanel\n", "scene", "chanel", "channel", 2),
    ("scene: anulus\n", "scene", "anulus", "annulus", 1),
    ("scene: channel\nkernel: m5\n", "kernel", "m5", "m4", 2),
    ("scene: channel\nscheme:\n  C: 1\n  name: isp\n", "scheme", "isp", "isph", 4),
    ("scene: channel\norientation: fixd\n", "orientation", "fixd", "fixed", 2),  # single plugin
]


@pytest.mark.parametrize("text,family,given,nearest,line", UNKNOWN_PLUGIN,
                         ids=[u[2] for u in UNKNOWN_PLUGIN])
def test_unknown_plugin_lists_registered_nearest_first(tmp_path, fake_registries, text, family,
                                                       given, nearest, line):
    path = write(tmp_path, text)
    (msg,) = problems(path)
    prefix = f"{path}:{line}: {family}.name: unknown {family} {given!r}; registered: "
    assert msg.startswith(prefix)
    listed = msg[len(prefix):].split(", ")
    assert sorted(listed) == fake_registries[family].names()  # all of them ...
    assert listed[0] == nearest  # ... the closest first


def test_section_without_a_name(tmp_path):
    path = write(tmp_path, "scene:\n  width: 3\n")
    (msg,) = problems(path)
    assert msg == f"{path}:1: scene: a scene section needs a 'name'; registered: annulus, channel"


OUT_OF_RANGE = [
    ("scene:\n  name: channel\n  width: -1\n", "scene.width", 3, "-1"),
    ("scene: channel\nscheme:\n  name: density_homogenization\n  C: 11\n", "scheme.C", 4, "11"),
    ("scene: channel\nscheme:\n  name: density_homogenization\n  iterations: 0\n",
     "scheme.iterations", 4, "0"),
    ("scene: channel\nkernel:\n  name: elliptic_m4\n  f: 1.0\n", "kernel.f", 4, "1.0"),
    ("scene: channel\nkernel:\n  name: m4\n  h: 0\n", "kernel.h", 4, "0"),
    ("scene: channel\norientation:\n  name: fixed\n  theta: 9.5\n", "orientation.theta", 4, "9.5"),
    ("scene: channel\nrun:\n  snapshots: -2\n", "run.snapshots", 3, "-2"),
    ("scene: channel\nrun:\n  threads: 0\n", "run.threads", 3, "0"),
    ("scene: channel\nseed: -1\n", "seed", 2, "-1"),
    ("scene:\n  name: channel\n  nx: many\n", "scene.nx", 3, "'many'"),
    ("scene:\n  name: channel\n  walls:\n    spacing: -0.5\n", "scene.walls.spacing", 4, "-0.5"),
]


@pytest.mark.parametrize("text,key,line,bad", OUT_OF_RANGE, ids=[o[1] for o in OUT_OF_RANGE])
def test_value_out_of_range(tmp_path, text, key, line, bad):
    path = write(tmp_path, text)
    (msg,) = problems(path)
    assert msg.startswith(f"{path}:{line}: {key}: ")
    assert msg.endswith(f"(got {bad})")


def test_several_problems_give_several_lines(tmp_path):
    path = write(tmp_path, """\
        scene:
          name: channel
          width: -3
          nxx: 4
        kernel:
          name: m4
          h: -1
        run:
          snapshots: -1
        seeed: 2
        """)
    msgs = problems(path)
    assert len(msgs) == 5
    expected = [(3, "scene.width"), (4, "scene.nxx"), (7, "kernel.h"), (9, "run.snapshots"),
                (10, "seeed")]
    for line, key in expected:
        assert sum(m.startswith(f"{path}:{line}: {key}: ") for m in msgs) == 1, (line, key, msgs)


def test_missing_scene(tmp_path):
    path = write(tmp_path, "kernel: m4\n")
    assert problems(path) == [f"{path}: scene: required, but missing"]


def test_empty_file(tmp_path):
    path = write(tmp_path, "")
    assert problems(path) == [f"{path}: scene: required, but missing"]


# ---------------------------------------------------------------------------------------------
# Files and YAML


@pytest.mark.parametrize("text,line,col", [
    ("scene:\n  name: channel\nkernel: m4: x\n", 3, 11),
    ("scene:\n  name: [a, b\nkernel: m4\n", 3, 7),
    ("scene:\n\tname: channel\n", 2, 1),
])
def test_yaml_syntax_error_gives_line_and_column(tmp_path, text, line, col):
    path = write(tmp_path, text)
    (msg,) = problems(path)
    assert msg.startswith(f"{path}:{line}:{col}: YAML syntax error: ")


def test_control_character_is_a_user_error(tmp_path):
    path = write(tmp_path, "scene:\n  name: \x07channel\n")
    (msg,) = problems(path)
    assert msg.startswith(f"{path}:2:9: YAML error: ")


def test_binary_file_is_a_user_error(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"\xff\xfe\x00\x01scene")
    (msg,) = problems(path)
    assert msg.startswith(f"{path}: ")


def test_duplicate_keys_are_errors(tmp_path):
    path = write(tmp_path, "scene: channel\nkernel: m4\nrun:\n  t_end: 3\nkernel: elliptic_m4\n")
    (msg,) = problems(path)
    assert msg == f"{path}:5: kernel: duplicate key (first at line 2)"


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    assert problems(path) == [f"{path}: no such file"]


def test_directory_is_not_a_config(tmp_path):
    (msg,) = problems(tmp_path)
    assert msg.startswith(f"{tmp_path}: cannot read")


def test_top_level_must_be_a_mapping(tmp_path):
    path = write(tmp_path, "- scene\n- kernel\n")
    assert problems(path) == [f"{path}: expected a mapping of sections at the top, found list"]


def test_load_yaml_line_map(tmp_path):
    path = write(tmp_path, "scene:\n  name: channel\n\n  walls:\n    rows: 2\nseed: 1\n")
    data, lines = load_yaml(path)
    assert data == {"scene": {"name": "channel", "walls": {"rows": 2}}, "seed": 1}
    assert lines == {("scene",): 1, ("scene", "name"): 2, ("scene", "walls"): 4,
                     ("scene", "walls", "rows"): 5, ("seed",): 6}


# ---------------------------------------------------------------------------------------------
# --set overrides


def test_overrides_are_typed(tmp_path):
    path = write(tmp_path, GOOD)
    cfg = load_config(path, ["seed=7", "run.figures=false", "run.t_end=1e3", "scene.width=12.5",
                             "scene.nx=40", "run.sample_every=null"])
    assert cfg.seed == 7 and type(cfg.seed) is int
    assert cfg.run.figures is False
    assert cfg.run.t_end == 1000.0
    assert cfg.scene.width == 12.5 and cfg.scene.nx == 40
    assert cfg.run.sample_every is None


def test_override_nested_keys(tmp_path):
    cfg = load_config(write(tmp_path, GOOD), ["scene.walls.rows=5", "scene.walls.spacing=0.5"])
    assert cfg.scene.walls.rows == 5 and cfg.scene.walls.spacing == 0.5
    assert cfg.scene.width == 20.0  # the rest of the section stays


def test_override_does_not_touch_the_input():
    data = {"scene": {"name": "channel", "width": 3.0}}
    out = apply_overrides(data, ["scene.width=4", "kernel.h=2"])
    assert data == {"scene": {"name": "channel", "width": 3.0}}
    assert out["scene"]["width"] == 4


def test_override_an_omitted_section_keeps_its_default_plugin(tmp_path):
    cfg = load_config(write(tmp_path, GOOD), ["scheme.C=2", "viscosity.name=morris",
                                              "viscosity.nu=0.3"])
    assert (cfg.scheme.name, cfg.scheme.C) == ("density_homogenization", 2.0)
    assert (cfg.viscosity.name, cfg.viscosity.nu) == ("morris", 0.3)


def test_override_into_a_bare_name_section(tmp_path):
    cfg = load_config(write(tmp_path, "scene: channel\nkernel: elliptic_m4\n"),
                      ["kernel.f=0.6", "scene.width=9"])
    assert (cfg.kernel.name, cfg.kernel.f) == ("elliptic_m4", 0.6)
    assert (cfg.scene.name, cfg.scene.width) == ("channel", 9.0)


def test_changing_name_drops_params_the_new_plugin_does_not_take(tmp_path):
    path = write(tmp_path, "scene: channel\nkernel:\n  name: elliptic_m4\n  h: 1.3\n  f: 0.5\n")
    cfg = load_config(path, ["kernel.name=m4"])
    assert (cfg.kernel.name, cfg.kernel.h) == ("m4", 1.3)  # h is common, f is not m4's
    cfg = load_config(path, ["kernel=m4"])
    assert (cfg.kernel.name, cfg.kernel.h) == ("m4", 1.3)
    cfg = load_config(path, ["scene.name=annulus"])
    assert cfg.scene.name == "annulus" and cfg.scene.r_inner == 26.0


def test_name_change_applies_before_params_whatever_the_order(tmp_path):
    path = write(tmp_path, GOOD)
    for order in (["kernel.f=0.6", "kernel.name=elliptic_m4"],
                  ["kernel.name=elliptic_m4", "kernel.f=0.6"]):
        cfg = load_config(path, order)
        assert (cfg.kernel.name, cfg.kernel.f) == ("elliptic_m4", 0.6)
    # Asking for a parameter the new plugin does not have is still an error.
    elliptic = write(tmp_path, "scene: channel\nkernel:\n  name: elliptic_m4\n", "e.yaml")
    (msg,) = problems(elliptic, ["kernel.f=0.6", "kernel.name=m4"])
    assert msg.startswith(f"{elliptic}: kernel.f: unknown key; did you mean ")
    assert msg.endswith("allowed: h, name")


def test_override_errors_name_no_file_line(tmp_path):
    path = write(tmp_path, GOOD)
    (msg,) = problems(path, ["scene.width=-3"])
    assert msg == f"{path}: scene.width: Input should be greater than 0 (got -3)"


def test_unknown_name_by_override(tmp_path):
    path = write(tmp_path, GOOD)
    (msg,) = problems(path, ["scheme.name=isp"])
    assert msg.startswith(f"{path}: scheme.name: unknown scheme 'isp'; registered: isph, ")


@pytest.mark.parametrize("bad", ["kernel.h", "=3", " =1"])
def test_malformed_override(tmp_path, bad):
    (msg,) = problems(write(tmp_path, GOOD), [bad])
    assert "expected KEY=VALUE" in msg


# ---------------------------------------------------------------------------------------------
# The schema follows the installed plugins


def test_config_model_lists_installed_families(fake_registries):
    fields = config_model().model_fields
    assert set(fields) == {*config.FAMILIES, "run", "seed"}
    assert fields["scene"].is_required()
    assert not fields["kernel"].is_required()


def test_families_without_plugins_are_left_out(tmp_path, use_registries):
    use_registries({"scene": [FakeChannel], "kernel": [M4Kernel]})
    assert set(config_model().model_fields) == {"scene", "kernel", "run", "seed"}
    cfg = load_config(write(tmp_path, GOOD))  # the defaults of absent families are not imposed
    assert cfg.kernel.name == "m4" and cfg.scene.name == "channel"


def test_default_plugin_not_installed_makes_the_section_required(tmp_path, use_registries):
    class Other(FakeDensityHomogenization):
        name = "other_scheme"

    use_registries({"scene": [FakeChannel], "kernel": [M4Kernel], "scheme": [Other]})
    path = write(tmp_path, GOOD)
    assert problems(path) == [f"{path}: scheme: required, but missing"]
    assert load_config(path, ["scheme=other_scheme"]).scheme.name == "other_scheme"


def test_model_follows_the_registries(use_registries):
    use_registries({"scene": [FakeChannel], "kernel": [M4Kernel]})
    assert "viscosity" not in config_model().model_fields
    use_registries({"scene": [FakeChannel], "kernel": [M4Kernel], "viscosity": [FakeMorris]})
    assert "viscosity" in config_model().model_fields  # the cached model was rebuilt
    # One plugin: the section is its model; a wrong name is still named as such.
    with pytest.raises(UserError) as exc:
        validate({"scene": "channel", "viscosity": "morriss"})
    (msg,) = exc.value.problems
    assert msg == "<config>: viscosity.name: unknown viscosity 'morriss'; registered: morris"


def test_error_text_has_no_pydantic_noise(tmp_path):
    msgs = problems(write(tmp_path, "scene:\n  name: channel\n  width: -1\n  wdth: 2\n"))
    for m in msgs:
        assert "errors.pydantic.dev" not in m and "type=" not in m
        assert re.match(r"^\S+:\d+: scene\.", m)
