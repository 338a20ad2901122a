import copy
import dataclasses
import re

import numpy as np
import pytest

from seg_env import available_scenarios, load_scenario
from seg_env.resources import scenario_files
from seg_env.scenario import Container

PAPER = [
    "fig12_no_friction",
    "fig14_medium",
    "fig15_large",
    "mixing_large",
    "mixing_medium",
    "pile_cone",
    "pile_large",
    "pile_medium",
    "pile_small",
]


def test_bundled_scenarios_are_the_papers_the_mixing_tasks_and_the_poured_cone():
    assert available_scenarios() == sorted(PAPER)


def test_fig14_is_the_papers_setup():
    sc = load_scenario("fig14_medium")
    assert (sc.container.width, sc.container.height) == (55, 60)
    assert [(g.species, g.count, g.cells) for g in sc.particles] == [
        ("small", 800, 1),
        ("medium", 4, 31),
    ]
    assert sc.initial.method == "layered" and sc.cycles == 200
    lift = sc.lift_profile()
    assert lift.shape == (55,) and lift.max() == 3 and lift[27] == 3
    assert lift[0] < lift[27] and lift[-1] < lift[27]
    assert np.array_equal(lift, lift[::-1])


def test_wall_layer_profile_holds_back_only_the_columns_by_the_walls():
    sc = load_scenario("fig14_medium")
    assert sc.container.profile.shape == "wall_layer"
    assert sc.lift_profile().tolist() == [1] * 4 + [3] * 47 + [1] * 4
    assert sc.lift_profile(5).tolist() == [2] * 4 + [5] * 47 + [2] * 4
    narrow = sc.with_profile(wall_layer=1, edge_ratio=0.0)
    assert narrow.lift_profile().tolist() == [0] + [3] * 53 + [0]
    with pytest.raises(ValueError, match="container.profile.wall_layer: got 40"):
        sc.with_profile(wall_layer=40)


def test_fig12_has_uniform_lift_4():
    sc = load_scenario("fig12_no_friction")
    assert set(sc.lift_profile().tolist()) == {4}
    assert sc.n_particles == 2540


def test_path_and_dict_load(small_mixed, tmp_path):
    path = scenario_files()["fig15_large"]
    assert load_scenario(str(path)).name == "fig15_large"
    assert load_scenario(small_mixed).n_particles == 153


def test_user_scenarios_add_to_the_bundled_ones_and_win_on_a_name(tmp_path, monkeypatch):
    bundled = available_scenarios()
    text = scenario_files()["fig14_medium"].read_text()
    (tmp_path / "my_bed.yaml").write_text(text + "\ncycles: 7\n")
    (tmp_path / "fig15_large.yaml").write_text(text + "\ncycles: 3\n")
    monkeypatch.setenv("SEG_ENV_SCENARIOS", str(tmp_path))
    assert available_scenarios() == sorted({*bundled, "my_bed"})
    assert load_scenario("my_bed").cycles == 7 and load_scenario("my_bed").name == "fig14_medium"
    assert load_scenario("fig15_large").cycles == 3  # the user's file wins
    assert load_scenario("fig14_medium").name == "fig14_medium"  # the bundled ones stay
    monkeypatch.delenv("SEG_ENV_SCENARIOS")
    assert load_scenario("fig15_large").cycles != 3


def test_custom_species_get_ids_from_4(small_mixed):
    small_mixed["particles"].append({"species": "huge", "r2": 21, "count": 1})
    sc = load_scenario(small_mixed)
    assert sc.particles[-1].species_id == 4 and sc.particles[-1].cells > 55


def _error(data, tmp_path):
    import yaml

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ValueError) as info:
        load_scenario(str(path))
    assert str(path) in str(info.value)
    return str(info.value)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d["container"].update(widht=3), "container.widht"),
        (lambda d: d["container"].update(width=0), "container.width"),
        (lambda d: d["container"].update(height=-5), "container.height"),
        (lambda d: d["container"].update(width=22.5), "container.width"),
        (lambda d: d["particles"][0].update(count=2.5), "particles[0].count"),
        (lambda d: d["particles"][0].update(count=True), "particles[0].count"),
        (lambda d: d["particles"][1].update(species="pebble"), "particles[1].species"),
        (lambda d: d["particles"][1].update(r2=9), "particles[1].r2"),
        (lambda d: d["particles"][0].update(count=600), "particles"),
        (lambda d: d["container"]["profile"].update(amplitude=7), "container.profile.amplitude"),
        (lambda d: d["container"]["profile"].update(shape="bell"), "container.profile.shape"),
        (lambda d: d["container"]["profile"].update(wall_layer=0), "container.profile.wall_layer"),
        (
            lambda d: d["container"]["profile"].update(shape="wall_layer", wall_layer=12),
            "container.profile.wall_layer",
        ),
        (lambda d: d["initial"].update(method="stack"), "initial.method"),
        (lambda d: d["dynamics"].update(friction=1.5), "dynamics.friction"),
        (lambda d: d["dynamics"].update(gravity=2), "dynamics.gravity"),
        (lambda d: d["dynamics"].update(fall_jitter=0.01), "dynamics.fall_jitter"),  # removed
    ],
)
def test_bad_scenarios_name_file_field_and_value(small_mixed, tmp_path, change, field):
    data = copy.deepcopy(small_mixed)
    data["dynamics"] = {}
    change(data)
    message = _error(data, tmp_path)
    assert f": {field}: got " in message
    assert "expected" in message


def test_particle_wider_than_the_box(small_mixed, tmp_path):
    small_mixed["container"]["width"] = 7
    small_mixed["particles"][0]["count"] = 10
    assert "particles[2].r2" in _error(small_mixed, tmp_path)


def test_unknown_scenario_lists_the_available_ones():
    with pytest.raises(ValueError, match=re.escape("fig14_medium")) as info:
        load_scenario("fig99")
    assert "'fig99'" in str(info.value)


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda sc: dataclasses.replace(sc.dynamics, restitution=2.0), "dynamics.restitution"),
        (lambda sc: dataclasses.replace(sc.dynamics, fall="sideways"), "dynamics.fall"),
        (lambda sc: dataclasses.replace(sc.dynamics, quiet_substeps=0), "dynamics.quiet_substeps"),
        (lambda sc: dataclasses.replace(sc.initial, method="sprinkle"), "initial.method"),
        (lambda sc: sc.with_profile(amplitude=99), "container.profile.amplitude"),
        (lambda sc: sc.with_profile(shape="zigzag"), "container.profile.shape"),
        (lambda sc: dataclasses.replace(sc.container, width=0), "container.width"),
        (lambda sc: dataclasses.replace(sc.container, height=5), "particles"),
        (lambda sc: dataclasses.replace(sc, cycles=-1), "cycles"),
        (lambda sc: dataclasses.replace(sc.particles[0], count=0), "count"),
    ],
)
def test_dataclasses_replace_cannot_bypass_the_checks(make, field):
    """Every dataclass validates itself in __post_init__, so a copy made with
    dataclasses.replace (as reproduce and the benchmarks do) is checked too."""
    sc = load_scenario("fig14_medium")
    with pytest.raises(ValueError, match=re.escape(field)):
        built = make(sc)
        if isinstance(built, Container):  # a container is checked again inside a scenario
            dataclasses.replace(sc, container=built)


@pytest.mark.parametrize("bad", [-1.0, 60.5, float("nan"), "24", None, True])
def test_a_bad_angle_of_repose_is_a_value_error_that_names_it(bad):
    data = {"name": "x", "container": {"width": 10, "height": 10},
            "particles": [{"species": "small", "count": 5}],
            "dynamics": {"angle_of_repose": bad}}  # fmt: skip
    with pytest.raises(ValueError, match="dynamics.angle_of_repose"):
        load_scenario(data)


def test_the_pour_source_is_centred_and_checked():
    from seg_env.scenario import InitialState

    assert InitialState(pour_width=1).source_columns(120) == (59, 59)
    assert InitialState(pour_width=4).source_columns(11) == (3, 6)
    assert InitialState().source_columns(7) == (0, 6)
    with pytest.raises(ValueError, match="initial.pour_width"):
        InitialState(pour_width=-1)
