"""navmem_lab.diagnostics: aliasing (which situations need memory, on cases where the answer is known),
and looking inside learners (the trace of every update, cut into Dyna steps)."""
import functools
import math
import os
import re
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


# -- the upper level: the exact yardstick ------------------------------------------

TWIN_LOOPS = "┌┐┌┐\n└┘└┘\n\npalettes:\n* sand\n"      # two identical loops side by side, not joined
HOOK = "╶┐\n.╵\n\npalettes:\n* sand\n"                 # dead end 1 (open east), curve 2, dead end 3 (open north)
TAILED_LOOP = "┌┬┐\n└┘╵\n\npalettes:\n* sand\n"         # a loop of four, with a tail to a dead end
TREE = "╶┬┐.\n.╵└╴\n\npalettes:\n* sand\n"              # a three-way with branches to three dead ends


def test_the_relative_moves_match_a_hand_built_table():
    """By hand on HOOK: into curve 2 by its west side (facing east) the open south side is on the right;
    the dead ends are left by turning back, the way the robot came in."""
    m = navmem.parse_map(HOOK, name="hook")
    assert lab.drivable_moves(m) == {("1", "E"): {"back": ("2", "W")}, ("2", "W"): {"right": ("3", "N")},
                                  ("3", "N"): {"back": ("2", "S")}, ("2", "S"): {"left": ("1", "E")}}
    assert lab.drivable_moves(m, compass=True) == {("1", "E"): {"E": ("2", "W")}, ("2", "W"): {"S": ("3", "N")},
                                                ("3", "N"): {"N": ("2", "S")}, ("2", "S"): {"W": ("1", "E")}}


@pytest.mark.parametrize("name", ["paper", "maze", "tmaze"])
def test_the_relative_moves_are_the_compass_moves_rotated(name):
    relative, compass = lab.drivable_moves(name), lab.drivable_moves(name, compass=True)
    assert relative.keys() == compass.keys() == set(navmem.places(navmem.load_map(name)))
    for (label, entry), moves in compass.items():
        assert {navmem.relative_side(entry, side): y for side, y in moves.items()} == relative[(label, entry)]
    m = navmem.load_map(name)                          # the behaviours drive every way the map has on but back,
    where, table = navmem.places(m), navmem.place_moves(m)          # and back at a dead end only
    for k, x in enumerate(where):
        ways = {exit: where[j] for exit, j in zip(navmem.RELATIVE_EXITS, table[k]) if j >= 0
                and (exit != "back" or m.region(x[0]).kind == "dead_end")}
        assert relative[x] == ways


def test_a_dead_end_is_left_by_turning_back_and_every_maze_start_can_be_told():
    m = navmem.parse_map(HOOK, name="hook")
    # by hand: from a dead end (1E or 3N, one class) the only move is back, into the curve, which shows
    # which dead end it was (curve right from 1, curve left from 3); a curve start is certain at once
    y = lab.localisation_yardstick(m)
    assert y["truth_aware"] == y["worst"] == y["taken"] == {("1", "E"): 1, ("2", "W"): 0, ("2", "S"): 0, ("3", "N"): 1}
    assert y["expected"] == {("1", "E"): 1.0, ("2", "W"): 0.0, ("2", "S"): 0.0, ("3", "N"): 1.0}
    minimum = lab.map_minimum("maze")                   # the bug: with the turn-back forbidden 12 starts never could
    assert None not in minimum.values() and max(lab.localisation_crossings("maze").values()) == 3
    assert lab.upper_aliasing("maze")["never"] == []


def test_arrival_by_hand():
    """HOOK, target region 3 from an unknown start in dead end 1: back into the curve (certain now) and
    right into 3, 2 crossings; from 3 itself the robot, not knowing it, turns back too and must go round
    (left into 1, back, right into 3: 4 crossings); expected (2 + 4) / 2 = 3, taken from 1: 2."""
    a = lab.arrival_yardstick(navmem.parse_map(HOOK, name="hook"))
    assert a["expected"][(("1", "E"), "3")] == 3.0 and a["taken"][(("1", "E"), "3")] == 2
    assert a["expected"][(("1", "E"), "2")] == 1.0                   # either dead end: the curve after one
    assert a["expected"][(("2", "W"), "1")] == 3.0 and a["taken"][(("2", "W"), "1")] == 3
    assert (a["pairs"], a["reachable"]) == (8, 8) and a["mean"] == 2.0       # 4 ones and 4 threes


def test_a_loop_of_alike_curves_is_never_certain_without_the_compass_and_at_once_with_it():
    """By hand: round a loop of four curves every curve reads "curve right" one way round and "curve
    left" the other, and the next one reads the same: nothing ever tells them apart. With the compass
    the side the robot came in by and the class say which curve it is."""
    m = navmem.parse_map("┌┐\n└┘\n\npalettes:\n* sand\n", name="square")
    r = lab.upper_aliasing(m)
    assert set(r["yardstick"][False]["worst"].values()) == {None} and r["needs_landmark"]
    assert r["yardstick"][True]["truth_aware"] == r["yardstick"][True]["worst"] == dict.fromkeys(navmem.places(m), 0)
    assert all(len(twins) == 3 for twins in r["alike"].values())      # the other three, the same way round
    assert "no start can ever be certain" in r["verdict"]


def test_a_map_with_two_symmetric_starts_is_reported_as_needing_a_landmark():
    m = navmem.parse_map(TWIN_LOOPS, name="twins")
    r = lab.upper_aliasing(m)
    assert r["needs_landmark"] and len(r["never"]) == 16
    assert set(r["yardstick"][True]["worst"].values()) == {None}     # the compass cannot tell the loops apart either
    assert lab.indistinguishable(m, compass=True)[("1", "E")] == [("3", "E")]    # the same corner of the other loop
    assert ("3", "E") in r["alike"][("1", "E")]
    assert "needs a landmark" in r["verdict"]


def test_a_painted_map_tells_most_places_at_once():
    crossings = lab.localisation_crossings("paper-painted")
    # a painted curve or crossing shows its palette and how it opens: certain at once; a corridor looks
    # the same from both ends, so it needs one crossing
    m = navmem.load_map("paper-painted")
    assert all(k == (1 if m.region(label).kind in ("corridor", "four_way") else 0)
               for (label, _), k in crossings.items())


# The slow obvious search the yardstick is checked against: every move sequence (a policy that knows the
# truth), and every decision tree up to a depth (one that does not: the best worst case and the best
# expectation over the trees of that depth, a tree's branches chosen one by one).

def brute_force(m, compass, depth):
    moves = lab.drivable_moves(m, compass)
    where = list(moves)
    seen = {x: navmem.class_of_region(m, *x) for x in where}
    start = {x: frozenset(y for y in where if seen[y] == seen[x] and (not compass or y[1] == x[1])) for x in where}

    def after(S, move, c):
        return frozenset(moves[y][move] for y in S if move in moves[y] and seen[moves[y][move]] == c)

    def knowing(x, S, d):                    # some sequence of at most d moves from the true place x
        return len(S) == 1 or d > 0 and any(knowing(x2, after(S, move, seen[x2]), d - 1) for move, x2 in moves[x].items())

    @functools.cache
    def tree(S, d, stop):                    # (some tree of depth d certain whatever the truth, its least expectation)
        if stop(S):
            return True, 0.0
        if d == 0:
            return False, math.inf
        sure, best = False, math.inf
        for move in set.intersection(*(set(moves[y]) for y in S)):
            nexts = [moves[y][move] for y in S]
            branches = [(sum(seen[x] == c for x in nexts) / len(S), tree(after(S, move, c), d - 1, stop))
                        for c in {seen[x] for x in nexts}]
            sure = sure or all(b[0] for _, b in branches)
            best = min(best, 1 + sum(p * b[1] for p, b in branches))
        return sure, best

    def certain(S):
        return len(S) == 1

    def first(x, stop):
        return next((d for d in range(depth + 1) if tree(start[x], d, stop)[0]), None)

    out = {"truth_aware": {x: next((d for d in range(depth + 1) if knowing(x, start[x], d)), None) for x in where},
           "worst": {x: first(x, certain) for x in where},
           "expected": {x: tree(start[x], depth, certain)[1] for x in where}, "arrival": {}}
    for target in {x[0] for x in where}:
        def there(S, target=target):
            return all(y[0] == target for y in S)
        out["arrival"].update({(x, target): tree(start[x], depth, there)[1] for x in where if x[0] != target})
    return out


@pytest.mark.parametrize("text", [HOOK, TAILED_LOOP, TREE, TWIN_LOOPS, "paper", "loop"],
                         ids=["hook", "tailed_loop", "tree", "twin_loops", "paper", "loop"])
@pytest.mark.parametrize("compass", [False, True])
def test_the_yardstick_is_what_a_brute_force_search_finds(text, compass):
    m = navmem.load_map(text) if text in ("paper", "loop") else navmem.parse_map(text, name="small")
    depth = 40                                        # past any policy's longest way on these maps
    slow = brute_force(m, compass, depth)
    y, a = lab.localisation_yardstick(m, compass), lab.arrival_yardstick(m, compass)
    assert y["truth_aware"] == slow["truth_aware"] and y["worst"] == slow["worst"]
    assert y["expected"] == pytest.approx({x: (None if v == math.inf else v) for x, v in slow["expected"].items()})
    assert a["expected"] == pytest.approx({k: (None if v == math.inf else v) for k, v in slow["arrival"].items()})
    for x, k in y["worst"].items():                    # the lower bound, and the policy's own crossings
        if y["truth_aware"][x] is None:
            assert k is None and y["taken"][x] is None
        if k is not None:
            assert y["truth_aware"][x] <= y["taken"][x] <= k
    starts = {}                                       # the expectation is the mean of what the policy takes
    for x in y["worst"]:
        key = (navmem.class_of_region(m, *x), x[1] if compass else None)
        starts.setdefault(key, []).append(x)
    for xs in starts.values():
        if y["expected"][xs[0]] is not None:
            assert np.mean([y["taken"][x] for x in xs]) == pytest.approx(y["expected"][xs[0]])


def test_the_paper_and_maze_figures_are_the_issues():
    """The figures issue 22 measured with one session's own exhaustive search (perfect percepts)."""
    def spread(d):
        known = [v for v in d.values() if v is not None]
        return min(known), max(known), float(np.median(known))

    assert spread(lab.localisation_crossings("paper")) == (2, 7, 4.0)
    assert spread(lab.map_minimum("paper")) == (4, 7, 6.5)
    assert spread(lab.localisation_crossings("maze")) == (1, 3, 2.0)
    for name, without, with_ in (("paper", 7.67, 4.94), ("maze", 11.57, 10.79)):
        assert round(lab.arrival_yardstick(name)["mean"], 2) == without
        assert round(lab.arrival_yardstick(name, compass=True)["mean"], 2) == with_


def test_navmem_aliasing_upper_names_the_starts_that_need_a_landmark(tmp_path, capsys):
    path = tmp_path / "twins.txt"
    path.write_text(TWIN_LOOPS, encoding="utf-8")
    assert navmem_lab.main(["aliasing", "--upper", "--map", str(path)]) == 0
    out = capsys.readouterr().out
    assert "no percepts and moves ever tell these starts apart (each needs a landmark): 1E = " in out
    assert "region    1: E -/-/- -/-/-, S -/-/- -/-/-" in out


def test_navmem_aliasing_upper_says_plainly_that_tmaze_cannot_be_localised(capsys):
    assert navmem_lab.main(["aliasing", "--upper", "--map", "tmaze"]) == 0
    out = capsys.readouterr().out
    assert "map 'tmaze': without the compass no start can ever be certain of its place" in out
    assert "with the compass after 0 to 1, median 0.5" in out
    assert re.search(r"knowing the truth \(a lower bound\) +never +0 to 1, median 0.5\n", out)
    assert re.search(r"the best policy, expected \(mean of 336 pairs\) +4.03 \(26 of 336 can\) +4.46\n", out)
