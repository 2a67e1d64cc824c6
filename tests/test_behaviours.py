"""Behaviour plugins: the contract, discovery, broken plugins, the paper's fifteen and turn_back."""
import re
import sys
import types

import pytest
from helpers import PLUGIN_PROBLEMS, install_plugins

import navmem
import navmem_lab
from navmem import BehaviourError, BehaviourRegistry, check_behaviour

REGISTRY = BehaviourRegistry.discover()


MODULES = [(name, load()) for name, load in navmem._behaviour_modules(entry_points=True)]


@pytest.mark.parametrize("name, module", MODULES, ids=[n for n, _ in MODULES])
def test_every_discovered_behaviour_module_keeps_the_contract(name, module):
    b = check_behaviour(module)
    assert REGISTRY[b.name].origin.startswith(name)
    assert b.doc, "a behaviour says in its docstring what it does"


def test_the_papers_fifteen_and_turn_back():
    assert not REGISTRY.problems
    assert len(REGISTRY) == 16
    counts = {kind: len(REGISTRY.for_region(kind)) for kind in navmem.REGION_KINDS}
    assert counts == {"corridor": 1, "curve": 3, "three_way": 7, "four_way": 4, "dead_end": 1}
    back = REGISTRY["turn_back"]                              # the sixteenth, beyond the paper
    assert (back.region_kinds, back.exit, back.ends, back.at_sight) == (("dead_end",), "back", "region_left", False)
    assert "beyond the paper" in sys.modules["navmem_behaviours.turn_back"].__doc__
    three = {(b.entry, b.exit) for b in REGISTRY.for_region("three_way")}
    assert three == {("wall_ahead", "left"), ("wall_ahead", "right"), ("wall_left", "straight"),
                     ("wall_left", "right"), ("wall_right", "straight"), ("wall_right", "left"), ("any", "away")}
    assert {b.exit for b in REGISTRY.for_region("four_way")} == {"left", "right", "straight", "away"}
    assert REGISTRY["cross_corridor"].at_sight and not REGISTRY["curve_turn_right"].at_sight
    assert all(b.ends == "contact_released" for b in REGISTRY if b.exit == "away")


def plugin(**values):
    base = dict(NAME="hug_wall", REGION_KINDS=("corridor",), INPUTS=navmem.SIGHT, EXIT="straight",
                ENDS="region_left", __doc__="Hug the left wall.", __name__="student.hug_wall")
    base.update(values)
    return types.SimpleNamespace(**{k: v for k, v in base.items() if v is not None})


@pytest.mark.parametrize("values, words", [
    ({"NAME": "Hug Wall"}, "NAME = 'Hug Wall': must be a lower-case identifier"),
    ({"NAME": None}, "NAME is missing"),
    ({"REGION_KINDS": ("hall",)}, "REGION_KINDS = ('hall',): must be a non-empty tuple of corridor, curve"),
    ({"REGION_KINDS": "corridor"}, "must be a non-empty tuple"),
    ({"INPUTS": ("class_of_smell",)}, "INPUTS = ('class_of_smell',): must be a tuple of distinct inputs"),
    ({"EXIT": "up"}, "EXIT = 'up': must be one of straight, left, right, back, away"),
    ({"ENTRY": "wall_left"}, "only a three-way crossing has a wall to enter by"),
    ({"ENDS": "contact_released"}, "a go-away behaviour (EXIT 'away') ends when the contact is released"),
    ({"REWARDS": {"contact": "lots"}}, "REWARDS = {'contact': 'lots'}: must map some of contact, release"),
    ({"REWARDS": {"bonus": 1.0}}, "must map some of contact"),
    ({"TIMEOUT": 0}, "TIMEOUT = 0: must be a whole number of steps"),
])
def test_contract_breaches_are_named(values, words):
    with pytest.raises(BehaviourError) as info:
        check_behaviour(plugin(**values))
    assert str(info.value).startswith("behaviour student.hug_wall: ")
    assert words in str(info.value)


def test_a_good_student_plugin_with_its_own_rewards():
    b = check_behaviour(plugin(REWARDS={"contact": -2.0}, TIMEOUT=100))
    assert b.rewards["contact"] == -2.0 and b.rewards["right_region"] == navmem.DEFAULT_REWARDS["right_region"]
    assert b.timeout == 100 and b.doc == "Hug the left wall."


def installed_package(root, name, modules, entries):
    """A package with behaviour modules, 'installed' as a dist-info on a sys.path folder."""
    pkg = root / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for mod, text in modules.items():
        (pkg / f"{mod}.py").write_text(text)
    info = root / f"{name}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[navmem.behaviours]\n" + "".join(f"{e} = {name}.{e}\n" for e in entries))


GOOD = '"""Wiggle along a corridor."""\nNAME = "wiggle"\nREGION_KINDS = ("corridor",)\n' \
       'INPUTS = ("class_of_view", "class_of_contact")\nEXIT = "straight"\nENDS = "region_left"\n'


def test_installed_plugins_are_found_and_broken_ones_reported_by_module(tmp_path, monkeypatch):
    installed_package(tmp_path, "morebehaviours", {
        "wiggle": GOOD,
        "explodes": "raise RuntimeError('boom')\n",
        "sloppy": GOOD.replace('"wiggle"', '"sloppy"').replace('"straight"', '"sideways"'),
    }, ["explodes", "sloppy", "wiggle"])
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = BehaviourRegistry.discover()
    assert len(registry) == 17 and "morebehaviours.wiggle" in registry["wiggle"].origin
    problems = dict(registry.problems)
    assert set(problems) == {"morebehaviours.explodes (entry point 'explodes')",
                             "morebehaviours.sloppy (entry point 'sloppy')"}
    assert "cannot be imported: RuntimeError: boom" in problems["morebehaviours.explodes (entry point 'explodes')"]
    assert "EXIT = 'sideways'" in problems["morebehaviours.sloppy (entry point 'sloppy')"]


def test_a_plugin_named_as_a_built_in_is_reported_naming_both_and_skipped(tmp_path, monkeypatch):
    installed_package(tmp_path, "copycat", {"cross": GOOD.replace('"wiggle"', '"cross_corridor"')}, ["cross"])
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = BehaviourRegistry.discover()
    (module, message), = registry.problems
    assert module.startswith("copycat.cross") and "two behaviours are called 'cross_corridor'" in message
    assert "navmem_behaviours.cross_corridor" in message and "keeps the name, copycat.cross" in message
    assert "navmem_behaviours.cross_corridor" in registry["cross_corridor"].origin and len(registry) == 16
    with pytest.raises(BehaviourError, match="two behaviours are called 'curve_turn_left'"):
        registry.register(registry["curve_turn_left"])                 # registering by hand still refuses it


def test_unknown_behaviour_lists_the_names():
    with pytest.raises(navmem.NavmemError, match="no behaviour 'fly'; the behaviours are cross_corridor, curve_go_away"):
        REGISTRY["fly"]


# -- more of the contract, and a package of plugins most of them broken -----------

@pytest.mark.parametrize("values, words", [
    ({"ACTIONS": ()}, "ACTIONS = (): must be a non-empty tuple of distinct action names"),
    ({"ACTIONS": ("forward", "forward")}, "ACTIONS = ('forward', 'forward')"),
    ({"ACTIONS": "forward"}, "ACTIONS = 'forward'"),
    ({"REWARDS": {"contact": 1e300}}, "REWARDS = {'contact': 1e+300}: must map some of"),
])
def test_the_new_parts_of_the_contract_are_checked(values, words):
    module = type(sys)("student.hug")
    for key, value in {"NAME": "hug", "REGION_KINDS": ("corridor",), "INPUTS": navmem.SIGHT, "EXIT": "straight",
                       "ENDS": "region_left", **values}.items():
        setattr(module, key, value)
    with pytest.raises(BehaviourError, match=re.escape(f"behaviour student.hug: {words}")):
        navmem.check_behaviour(module)


def test_broken_plugins_are_reported_by_module_and_the_others_keep_working(tmp_path, monkeypatch):
    install_plugins(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = navmem.BehaviourRegistry.discover()
    problems = dict(registry.problems)
    assert set(problems) == {f"studentplugins.{n} (entry point {n!r})" for n in PLUGIN_PROBLEMS}
    for name, words in PLUGIN_PROBLEMS.items():
        assert words in problems[f"studentplugins.{name} (entry point {name!r})"], problems
    assert len(registry) == 17 and set(REGISTRY.behaviours) < set(registry.behaviours)
    wiggle = registry["wiggle"]
    assert wiggle.actions == ("forward", "spin_left", "spin_right")
    driven = []
    step = navmem.World.step
    monkeypatch.setattr(navmem.World, "step", lambda self, a: driven.append(a) or step(self, a))
    learner = navmem.train_behaviour("loop", wiggle, 200, seed=0)          # the good plugin learns ...
    assert learner.q.shape[-1] == 3 and {navmem.ACTION_NAMES[a] for a in driven} <= set(wiggle.actions)
    assert navmem_lab.load_learner(navmem_lab.save_learner(tmp_path / "w.npz", learner), registry=registry).q.shape[-1] == 3
    assert navmem.train_behaviour("loop", registry["cross_corridor"], 100, seed=0).q.any()   # ... and the paper's


def test_the_paper_reward_set_is_the_papers():
    assert navmem.PAPER_REWARDS == {"contact": -1.0, "release": 0.5, "progress": 0.0, "step": 0.0,
                                    "right_region": 10.0, "wrong_region": -10.0, "timeout": 0.0}
    assert set(navmem.PAPER_REWARDS) == set(navmem.DEFAULT_REWARDS)
    assert navmem.REWARD_SETS == {"default": navmem.DEFAULT_REWARDS, "paper": navmem.PAPER_REWARDS}
    b = check_behaviour(plugin(REWARDS={"contact": -2.0}))
    assert navmem.behaviour_rewards(b, "paper") == {**navmem.PAPER_REWARDS, "contact": -2.0}   # its own on top
    assert navmem.behaviour_rewards(b) == b.rewards
    with pytest.raises(navmem.NavmemError, match="reward_set = 'dense'"):
        navmem.behaviour_rewards(b, "dense")
