"""Settings: every field of every settings class refuses what is out of its range, naming the class,
the field and the range; zero and the edges are refused before anything is written; an unknown
action or behaviour lists the names. The lab's entry points (ablation, soak, reproduce) check their
arguments the same way, and are among the edge cases."""
import dataclasses
import math
import re

import pytest

import navmem
import navmem_lab
import navmem_lab as lab
from navmem import NavmemError

REGISTRY = navmem.BehaviourRegistry.discover()


SETTINGS = sorted({c for module in (navmem, navmem_lab) for c in vars(module).values()       # the lab's too
                    if isinstance(c, type) and dataclasses.is_dataclass(c) and c.__name__.endswith("Settings")},
                   key=lambda c: c.__name__)
FIELDS = [(cls, f) for cls in SETTINGS for f in dataclasses.fields(cls)]
NUMERIC = [(c, f) for c, f in FIELDS if f.type in ("int", "float")]
RANGE = re.compile(r"it must be (a number|an integer) in [\[(](-inf|-?[0-9.e+-]+), (inf|[0-9.e+-]+)[\])]$")


def test_the_settings_classes_are_all_found():
    assert {c.__name__ for c in SETTINGS} >= {"MapSettings", "RobotSettings", "CameraSettings", "LearningSettings",
                                              "BehaviourSettings", "CoordinatorSettings", "PIMDataSettings",
                                              "RegionSettings", "ViewSettings"}
    assert {f.type for _, f in FIELDS} <= {"int", "float", "bool", "str", "tuple", "int | None"}   # all checked below


OPTIONAL = [(c, f) for c, f in FIELDS if f.type == "int | None"]


@pytest.mark.parametrize("cls, f", OPTIONAL, ids=[f"{c.__name__}.{f.name}" for c, f in OPTIONAL])
def test_every_optional_count_takes_none_and_refuses_what_is_no_count(cls, f):
    """None means "derived from the others" (see the field's docstring); anything else must be in range."""
    assert getattr(cls(**{f.name: None}), f.name) is None
    for value in (-1, 0, math.nan, "1", True, 2.5):
        with pytest.raises(NavmemError) as info:
            cls(**{f.name: value})
        assert str(info.value).startswith(f"{cls.__name__}.{f.name} = {value!r} "), str(info.value)
        assert RANGE.search(str(info.value)), str(info.value)


@pytest.mark.parametrize("cls, f", NUMERIC, ids=[f"{c.__name__}.{f.name}" for c, f in NUMERIC])
@pytest.mark.parametrize("value", [-1, -0.001, math.nan, math.inf, -math.inf, "1", None, True, 1 + 2j],
                         ids=["-1", "-0.001", "nan", "inf", "-inf", "str", "None", "bool", "complex"])
def test_every_numeric_setting_refuses_bad_values_naming_class_field_and_range(cls, f, value):
    with pytest.raises(NavmemError) as info:
        cls(**{f.name: value})
    message = str(info.value)
    assert message.startswith(f"{cls.__name__}.{f.name} = {value!r} "), message
    assert RANGE.search(message), message


@pytest.mark.parametrize("cls, f", NUMERIC, ids=[f"{c.__name__}.{f.name}" for c, f in NUMERIC])
def test_every_numeric_setting_keeps_to_the_range_it_states(cls, f):
    """The range an error states is the range checked: its bounds, zero and the integers just outside."""
    with pytest.raises(NavmemError) as info:
        cls(**{f.name: -1})
    kind, low, high = RANGE.search(str(info.value)).groups()
    text = str(info.value)
    low_open = text[text.rindex(" in ") + 4] == "("
    high_open = text.endswith(")")
    lo, hi = float(low), float(high)
    candidates = [0, lo, hi] + ([lo - 1, hi + 1] if kind == "an integer" else [])
    for v in candidates:
        if not math.isfinite(v):
            continue
        value = int(v) if kind == "an integer" else float(v)
        inside = (v > lo if low_open else v >= lo) and (v < hi if high_open else v <= hi)
        try:
            cls(**{f.name: value})
        except NavmemError as err:
            assert not inside or not str(err).startswith(f"{cls.__name__}.{f.name} ="), (value, str(err))
        else:
            assert inside, f"{cls.__name__}.{f.name} = {value!r} was accepted outside {text}"


@pytest.mark.parametrize("cls, name", [(c, f.name) for c, f in FIELDS if f.type == "bool"])
def test_every_switch_refuses_what_is_not_true_or_false(cls, name):
    for value in ("yes", 1, None):
        with pytest.raises(NavmemError, match=rf"^{cls.__name__}\.{name} = .* must be True or False$"):
            cls(**{name: value})


@pytest.mark.parametrize("cls, name", [(c, f.name) for c, f in FIELDS if f.type == "str"])
def test_every_choice_lists_the_choices(cls, name):
    with pytest.raises(NavmemError, match=rf"^{cls.__name__}\.{name} = 'nonsense' is not one of '"):
        cls(**{name: "nonsense"})


@pytest.mark.parametrize("rows", [(40,), ("a", 60), (60, 40), (5, 5), (-1, 3), (0, 10_000), [40, 60], (True, 5)])
def test_view_rows_refuse_what_is_no_pair_of_rows(rows):
    with pytest.raises(NavmemError, match=r"ViewSettings.rows = .* 0 <= start < stop <= 4096"):
        navmem.ViewSettings(rows=rows)


N, INT = "it must be a number in", "it must be an integer in"
ZERO_AND_EDGES = [
    (lambda: navmem.LearningSettings(alpha=0.0), f"LearningSettings.alpha = 0.0 is out of range: {N} (0, 1]"),
    (lambda: navmem.LearningSettings(alpha=1.01), f"LearningSettings.alpha = 1.01 is out of range: {N} (0, 1]"),
    (lambda: navmem.BehaviourSettings(arcs=0), f"BehaviourSettings.arcs = 0 is out of range: {INT} [1, 360]"),
    (lambda: navmem.TurnedAngle(arcs=0), f"TurnedAngle.arcs = 0 is out of range: {INT} [1, 3600]"),
    (lambda: navmem.turned_angle_class(1.0, 0), "turned_angle_class.arcs = 0 is out of range"),
    (lambda: navmem.MapSettings(cell_size=0), f"MapSettings.cell_size = 0 is out of range: {N} (0, 10]"),
    (lambda: navmem.MapSettings(cells_per_tile=0), f"MapSettings.cells_per_tile = 0 is out of range: {INT} [3, 64]"),
    (lambda: navmem.RobotSettings(radius=0.0), "RobotSettings.radius = 0.0 is out of range"),
    (lambda: navmem.RobotSettings(dt=0.0), f"RobotSettings.dt = 0.0 is out of range: {N} (0, 1]"),
    (lambda: navmem.CameraSettings(width=0), f"CameraSettings.width = 0 is out of range: {INT} [4, 4096]"),
    (lambda: navmem.CameraSettings(baseline=0.0), f"CameraSettings.baseline = 0.0 is out of range: {N} (0, 10]"),
    (lambda: navmem.CameraSettings(fov=math.pi), "CameraSettings.fov = 3.14"),
    (lambda: navmem.ViewSettings(n_classes=0), "ViewSettings.n_classes = 0 is out of range"),
    (lambda: navmem_lab.PIMDataSettings(per_region=0), f"PIMDataSettings.per_region = 0 is out of range: {INT} [1, 100000]"),
    (lambda: navmem.CoordinatorSettings(max_activations=0), "CoordinatorSettings.max_activations = 0 is out of range"),
    (lambda: navmem.CoordinatorSettings(region_frames=0), "CoordinatorSettings.region_frames = 0 is out of range"),
    (lambda: navmem.LearningSettings(model_outcomes=0), "LearningSettings.model_outcomes = 0 is out of range"),
    (lambda: navmem.LearningSettings(exploration_scale=0.0), "LearningSettings.exploration_scale = 0.0 is out of"),
    (lambda: navmem.DynaModel(keep=0), "DynaModel.keep = 0 is out of range"),
    (lambda: navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 0), "train_behaviour.iterations = 0"),
    (lambda: navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 10, every=0), "train_behaviour.every = 0"),
    (lambda: lab.ablation("dyna", seeds=0), f"ablation.seeds = 0 is out of range: {INT} [1, 1000]"),
    (lambda: lab.ablation("memory", tests=0), "ablation.tests = 0 is out of range"),
    (lambda: lab.soak("loop", physics_steps=0), "soak.physics_steps = 0 is out of range"),
    (lambda: lab.reproduce("unused", seed=-1), "reproduce.seed = -1 is out of range"),
]


@pytest.mark.parametrize("make, words", ZERO_AND_EDGES, ids=[w.split(" =")[0] for _, w in ZERO_AND_EDGES])
def test_zero_and_edge_values_are_refused_with_the_range(make, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(NavmemError) as info:
        make()
    assert words in str(info.value)
    assert not list(tmp_path.iterdir())                   # refused before anything was written


def test_unknown_action_and_behaviour_names_list_the_names():
    world = navmem.World("loop", seed=0)
    with pytest.raises(NavmemError, match="unknown action 'fly'; the actions are forward, curve_left, curve_right, "
                                          "spin_left, spin_right, back"):
        world.step("fly")
    with pytest.raises(NavmemError, match=r"action 6 is not an action name .* nor an index 0..5"):
        world.step(6)
    with pytest.raises(NavmemError, match="no behaviour 'fly'; the behaviours are cross_corridor, "):
        REGISTRY["fly"]
    with pytest.raises(NavmemError, match="no behaviour 'fly'"):
        lab.ablation("memory", behaviours=["curve_turn_right", "fly"])     # before any learning
    with pytest.raises(NavmemError, match="behaviour cross_corridor does not use the turned angle"):
        lab.ablation("memory", behaviours=["cross_corridor"])


@pytest.mark.parametrize("depth", [(0.3, 0.1), (-0.1, 0.2), (0.1, 0.9), (0.1,), ("a", 0.2), 0.2])
def test_entry_depth_refuses_what_is_no_pair_of_depths(depth):
    with pytest.raises(NavmemError, match=r"PIMDataSettings.entry_depth = .* 0 <= near <= far <= 0.8"):
        navmem_lab.PIMDataSettings(entry_depth=depth)
    assert navmem_lab.PIMDataSettings(entry_depth=[0.1, 0.2]).entry_depth == (0.1, 0.2)   # as JSON gives it back
