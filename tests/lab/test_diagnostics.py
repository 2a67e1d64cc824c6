"""navmem_lab.diagnostics: aliasing (which situations need memory, on cases where the answer is known),
and looking inside learners (the trace of every update, cut into Dyna steps)."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import navmem
import navmem_lab
import navmem_lab as lab
from navmem import DynaModel, LearningSettings, Update, dyna_q_step, q_update
from navmem_lab import percept_mixing

ROOT = Path(navmem.__file__).resolve().parent


# -- aliasing ---------------------------------------------------------------------

def test_mixing_by_hand():
    ahead, left = (True, False, False), (False, True, False)
    assert percept_mixing([[0], [0], [1]], [ahead, ahead, left]) == (2, 0.0, 0.0)       # each percept, one need
    groups, ambiguous, wrong = percept_mixing([[0], [0], [0], [0]], [ahead, ahead, ahead, left])
    assert (groups, ambiguous, wrong) == (1, 1.0, 0.25)                                  # one percept, two needs
    either = (True, True, False)                                                         # both will do
    assert percept_mixing([[0], [0]], [either, left]) == (1, 0.0, 0.0)
    assert percept_mixing(np.empty((0, 2)), np.empty((0, 3), bool)) == (0, 0.0, 0.0)


def test_a_few_odd_situations_do_not_make_a_percept_ambiguous():
    ahead, right = (True, False, False), (False, False, True)
    needs = [ahead] * 95 + [right] * 5
    assert percept_mixing([[0]] * 100, needs) == (1, 0.0, pytest.approx(0.05))
    assert percept_mixing([[0]] * 100, [ahead] * 85 + [right] * 15)[1] == 1.0


def test_memory_separates_what_the_percept_mixes():
    ahead, left = (True, False, False), (False, True, False)
    percept = [[5], [5], [5], [5]]
    with_memory = [[5, 0], [5, 0], [5, 2], [5, 2]]
    needs = [ahead, ahead, left, left]
    assert percept_mixing(percept, needs)[2] == 0.5 and percept_mixing(with_memory, needs)[2] == 0.0


@pytest.fixture(scope="module")
def long_loop(tmp_path_factory):
    path = tmp_path_factory.mktemp("maps") / "long.txt"
    path.write_text("F---7\nL---J\n", encoding="utf-8")
    return lab.aliasing(str(path))


def test_a_straight_corridor_needs_no_memory(long_loop):
    row = next(r for r in long_loop["rows"] if r.behaviour == "cross_corridor")
    assert row.wrong < lab.AMBIGUOUS_SHARE and "cross_corridor" not in long_loop["needs_memory"]
    only = lab.aliasing("loop", behaviours=["cross_corridor"])
    assert only["verdict"].startswith("map 'loop': no memory needed")


def test_a_blind_curve_needs_memory_and_the_turned_angle_helps(long_loop):
    for name in ("curve_turn_left", "curve_turn_right"):
        row = next(r for r in long_loop["rows"] if r.behaviour == name)
        assert row.groups <= len(navmem.CONTACT_CLASSES)        # blind: the class of contact is all it has
        assert row.wrong >= 0.2 and row.wrong - row.wrong_memory >= lab.MEMORY_GAIN
        assert row.groups_memory > row.groups
        assert name in long_loop["needs_memory"]
    assert long_loop["verdict"].startswith("map 'long': memory needed: ")


def test_more_arcs_never_make_a_policy_more_wrong(long_loop):
    for kind, curve in long_loop["sweep"].items():
        arcs, _, wrong = zip(*curve)
        assert arcs == (1, 2, 4, 8, 16, 32)
        assert all(b <= a + 1e-12 for a, b in zip(wrong, wrong[1:])), kind   # 2^k arcs refine 2^(k-1)
    (_, _, wrong), (_, _, wrong_memory) = long_loop["overall"]
    assert wrong_memory < wrong


def test_every_situation_is_free_inside_its_region_and_faces_along_the_way():
    world = navmem.World("loop", seed=0)
    region = world.map.regions[0]                                          # a curve
    entry, exit = region.openings
    poses, contacts, right, turned = navmem_lab.diagnostics._situations(world, region, entry, exit)
    assert len(poses) > 1000 and turned.shape == (len(poses), 3)
    assert all(world.map.region_at(x, y) is region and world.is_free(x, y) for x, y, _ in poses[::50])
    assert right.any(axis=1).all()                                         # something is always right
    assert set(np.unique(contacts)) <= set(navmem.CONTACT_CLASSES)


def test_aliasing_refuses_unknown_names_and_maps_without_behaviours(tmp_path):
    with pytest.raises(navmem.NavmemError, match="no behaviour 'fly'"):
        lab.aliasing("loop", behaviours=["fly"])
    with pytest.raises(navmem.NavmemError, match="no behaviour to diagnose"):
        lab.aliasing("loop", behaviours=["four_way_left"])


def test_aliasing_command_prints_a_verdict_and_draws(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-m", "navmem_lab", "aliasing", "--map", "loop", "-o", str(tmp_path / "a.png")],
                         capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].split()[:2] == ["behaviour", "percept"]
    assert any(line.startswith("curve_turn_right") and "blind" in line for line in lines)
    assert "map 'loop': memory needed:" in out.stdout and "memory needed by: curve_turn_left" in out.stdout
    assert "cross_corridor: " in out.stderr                                # progress
    assert (tmp_path / "a.png").stat().st_size > 10_000


# -- the trace of every update (``learner``: conftest.py) -------------------------

def test_a_dyna_step_records_one_real_and_planning_steps_planning_updates():
    rng = np.random.default_rng(0)
    q, model, trace = np.zeros((5, 2)), DynaModel(keep=3), []
    settings = LearningSettings(planning_steps=4)
    for k in range(20):
        s, a = k % 4, k % 2
        dyna_q_step(q, model, s, a, float(k % 3 == 0), s + 1, s == 3, settings, rng, trace)
    kinds = [u.kind for u in trace]
    assert len(trace) == 20 * 5 and kinds == ["real", "planning", "planning", "planning", "planning"] * 20
    steps = lab.dyna_steps(trace)
    assert len(steps) == 20 and all(len(p) == 4 for _, p in steps)
    replay = np.zeros((5, 2))                 # the trace holds every change: replayed, it makes the table
    for u in trace:
        assert replay[u.state][u.action] == pytest.approx(u.old)
        replay[u.state][u.action] = u.new
    assert replay.tobytes() == q.tobytes()


def test_the_real_update_in_the_trace_is_q_update_and_a_function_can_record():
    q = np.array([[0.0, 1.0], [2.0, 0.5]])
    seen = []
    dyna_q_step(q.copy(), DynaModel(), 0, 1, 1.0, 1, False, LearningSettings(planning_steps=0),
                np.random.default_rng(0), seen.append)
    assert seen == [Update("real", 0, 1, 1.0, q_update(q, 0, 1, 1.0, 1, 0.45, 0.8))]


def test_a_learner_traces_exactly_planning_steps_updates_per_decision(learner):
    trace = []
    before = learner.iterations
    learner.learn(60, trace=trace)
    decisions = learner.iterations - before
    steps = lab.dyna_steps(trace)
    assert len(steps) == decisions
    assert all(len(p) == learner.learning.planning_steps for _, p in steps)
    assert {u.state for u in trace} <= set(np.ndindex(learner.q.shape[:3]))


def test_dyna_steps_refuses_a_trace_that_starts_with_planning():
    with pytest.raises(navmem.NavmemError, match="must begin with a real update"):
        lab.dyna_steps([Update("planning", (0, 0, 0), 1, 0.0, 1.0)])


# -- the upper level: which starts can be told apart ----------------------------

TWIN_LOOPS = "┌┐┌┐\n└┘└┘\n\npalettes:\n* sand\n"      # two identical loops side by side, not joined


def test_a_map_with_two_symmetric_starts_is_reported_as_needing_a_landmark():
    m = navmem.parse_map(TWIN_LOOPS, name="twins")
    r = lab.upper_aliasing(m)
    assert r["needs_landmark"] and len(r["never"]) == 16 and set(r["crossings"].values()) == {None}
    assert r["alike"][("1", "E")] == [("3", "E")]          # the same corner of the other loop
    assert "needs a landmark" in r["verdict"] and "1E" in r["verdict"]


def test_a_loop_of_alike_curves_is_certain_after_one_crossing():
    """By hand: round a loop of four curves all read "curve right" (or all "curve left"), so one
    look leaves four places; the side the robot then leaves by is open in only one of them."""
    m = navmem.parse_map("┌┐\n└┘\n\npalettes:\n* sand\n", name="square")
    r = lab.upper_aliasing(m)
    assert r["crossings"] == dict.fromkeys(navmem.places(m), 1)
    assert not r["needs_landmark"] and r["alike"] == {}


def test_a_painted_map_tells_most_places_at_once():
    crossings = lab.localisation_crossings("paper-painted")
    # a painted curve or crossing shows its palette and how it opens: certain at once; a corridor looks
    # the same from both ends, so it needs one crossing
    m = navmem.load_map("paper-painted")
    assert all(k == (1 if m.region(label).kind in ("corridor", "four_way") else 0)
               for (label, _), k in crossings.items())


def test_navmem_aliasing_upper_names_the_starts_that_need_a_landmark(tmp_path, capsys):
    path = tmp_path / "twins.txt"
    path.write_text(TWIN_LOOPS, encoding="utf-8")
    assert navmem_lab.main(["aliasing", "--upper", "--map", str(path)]) == 0
    out = capsys.readouterr().out
    assert "start 1E cannot be told apart from 3E: needs a landmark" in out
    assert "region    1: E -, S -" in out
