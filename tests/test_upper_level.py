"""8. The upper level knows only what the robot senses: its percepts, its odometry (from an unknown
offset), the behaviour it ran and the exit that odometry says it took; never a compass side, the true
region or the true pose. It stops when it believes it has arrived; a belief no place fits starts again."""
import math

import numpy as np
import pytest
from helpers import dense_transition, rotate_map, turned_side

import navmem
from navmem import CoordinatorSettings, GroundTruthPerception, NavmemError

PAPER = navmem.load_map("paper")
OPPOSITE = navmem.OPPOSITE_SIDE


def moving_robot(m, seed=5):
    """Learners whose tables are random: a policy that drives about, crosses borders and hits walls."""
    rng = np.random.default_rng(seed)
    learners = {b.name: navmem.BehaviourLearner(m, b, seed=0) for b in navmem.behaviour_registry()
                if navmem.scenarios(m, b)}
    for learner in learners.values():
        learner.q = rng.normal(size=learner.q.shape)
    return learners


def traced(c):
    """Record the belief after every step the coordinator takes with it (reset, update, predict, reorient)."""
    trace = []
    for name in ("reset", "update", "predict", "reorient"):
        step = getattr(c.belief, name)

        def recorded(*args, step=step, name=name):
            out = step(*args)
            trace.append((name, c.belief.p.copy()))
            return out
        setattr(c.belief, name, recorded)
    return trace


def run(m, learners, offset=0.0, compass=False, seed=1, watch=None, **task):
    c = navmem.Coordinator(m, learners, GroundTruthPerception(), seed=0,
                           settings=CoordinatorSettings(max_activations=8, compass=compass))
    c.odometry_offset = offset
    trace = traced(c)
    result = c.navigate(rng=np.random.default_rng(seed), watch=watch, **task)
    return result, trace


@pytest.fixture(scope="module")
def learners():
    return moving_robot(PAPER)


@pytest.mark.parametrize("compass", [False, True])
def test_no_frame_but_the_robots_own(learners, compass):
    """The robot's odometry starts at an unknown offset from the world's frame: every choice and every
    belief are the same whatever that offset is. A compass side read from the odometry would move."""
    base, trace = run(PAPER, learners, 0.0, compass, start=6, target=12, known=False, entry="W")
    assert base.regions >= 6 and len(trace) > 10                  # it crossed borders and believed by them
    for degrees in (90, 180, 270, 37, 200.5):
        task, other = run(PAPER, learners, math.radians(degrees), compass, start=6, target=12, known=False,
                          entry="W")
        assert task == base, degrees
        assert [n for n, _ in other] == [n for n, _ in trace]
        assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(other, trace)), degrees


def reference_beliefs(m, moves):
    """The dense filter (dense_transition, belief_update, by hand) of the true relative exits and
    classes: uniform, then for each activation its crossings' relative exits, then the class seen
    (perfect) or, after a go-away backed across, every place turned to face the way back."""
    where = navmem.places(m)
    classes = navmem.classes_of_region(m)
    L = navmem.observation_model(np.eye(len(classes)), [classes.index(navmem.class_of_region(m, *x)) for x in where])
    b = navmem.start_belief(m)
    out = []
    for kind, value in moves:
        if kind == "look":
            b = navmem.belief_update(b, L[classes.index(value)])
        elif kind == "exit":
            b = navmem.belief_predict(b, dense_transition(m, value))
        else:                                               # turned: (r, e) -> (r, opposite e) where open
            turned = np.zeros_like(b)
            for k, (label, side) in enumerate(where):
                back = (label, OPPOSITE[side])
                turned[where.index(back) if back in where else k] += b[k]
            b = turned
        out.append(b)
    return out


@pytest.mark.parametrize("compass", [False, True])
def test_the_belief_is_the_relative_filter_of_what_the_robot_truly_did(learners, compass):
    """Told apart by what the simulator knows: the true relative exit of every crossing and the true
    class of every look. Without a compass the coordinator's belief is exactly that filter; with one it
    is sharper (it knows the sides), so the same check fails."""
    truth = {"entry": "W", "region": PAPER.region(6), "moves": [("look", navmem.class_of_region(PAPER, 6, "W"))]}
    away = {b.name for b in navmem.behaviour_registry() if b.exit == "away"}

    def watch(world, moment):
        if world.region is not truth["region"] and world.region is not None:
            side = PAPER.side_towards(truth["region"], world.region)
            truth["moves"].append(("exit", navmem.relative_side(truth["entry"], side)))
            truth["region"], truth["entry"] = world.region, OPPOSITE[side]
            truth["crossed"] = True
        if moment.ended and moment.outcome is not None and truth.pop("crossed", False):
            if moment.behaviour in away:
                truth["moves"].append(("turned", None))
                truth["entry"] = navmem.entry_behind(world.region, world.pose.theta, truth["entry"])
            else:
                truth["moves"].append(("look", navmem.class_of_region(PAPER, world.region, truth["entry"])))

    task, trace = run(PAPER, learners, 0.3, compass, watch=watch, start=6, target=12, known=False, entry="W")
    steps = [p for name, p in trace if name != "reset"]
    want = reference_beliefs(PAPER, truth["moves"])
    assert task.regions >= 6 and len(want) == len(steps)
    same = all(np.allclose(a, b, atol=1e-12, rtol=0) for a, b in zip(steps, want))
    assert same != compass


def teleporting(m):
    """A run_activation that takes the robot across the exit its behaviour is for, into the next region's
    entry pose (a go-away, or an exit the true region lacks, stays put)."""
    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):
        if exit is None:
            return navmem.Activation(b.name, region.label, entry, exit, 3, 0.0, 0, "timeout")
        across = m.neighbours(region)[exit]
        world.reset(navmem.entry_pose(world, across, OPPOSITE[exit], np.random.default_rng(0)))
        return navmem.Activation(b.name, region.label, entry, exit, 5, 1.0, 0, "right_region")
    return scripted


@pytest.mark.parametrize("quarters", [1, 2, 3])
def test_a_turned_map_gives_the_same_choices_and_beliefs_that_turn_with_it(monkeypatch, quarters):
    """The paper's rotation: on the paper map turned by quarter turns (its text rewritten), the same task
    from an unknown start runs the same behaviours, and every belief is the first map's, place for turned
    place (region, its side turned)."""
    turned = rotate_map(PAPER, quarters)
    runs = {}
    for m in (PAPER, turned):
        monkeypatch.setattr(navmem, "run_activation", teleporting(m))
        c = navmem.Coordinator(m, moving_robot(m), GroundTruthPerception(), seed=0,
                               settings=CoordinatorSettings(max_activations=12))
        c.odometry_offset = 0.4 * quarters if m is turned else 0.0
        trace = traced(c)
        entry = "W" if m is PAPER else turned_side("W", quarters)
        runs[m.name] = (c.navigate(start=6, target=9, known=False, entry=entry, rng=np.random.default_rng(2)), trace)
    (task, trace), (task2, trace2) = runs[PAPER.name], runs[turned.name]
    assert task.route == task2.route and task.success and task2.success and task.activations >= 3
    where, there = navmem.places(PAPER), navmem.places(turned)
    order = [there.index((label, turned_side(side, quarters))) for label, side in where]
    assert [n for n, _ in trace] == [n for n, _ in trace2]
    assert all(np.allclose(b[order], a, atol=1e-12, rtol=0) for (_, a), (_, b) in zip(trace, trace2))


def test_it_stops_when_it_believes_it_has_arrived_and_a_wrong_belief_is_a_false_arrival(monkeypatch):
    # Told its start (corridor 6, entered by W) and seeing nothing that tells places apart (a confusion
    # of ones), the belief moves by the exits alone. Each activation secretly carries the robot across
    # two regions with no step shown: it counts one crossing, believes it is one region on, and stops
    # in the target it believes in, truly elsewhere: a false arrival, not a success.
    def skip_one(world, b, q, perceive, region, entry, exit, rng, **kw):
        across = PAPER.neighbours(region)[exit]
        side = next(s for s in across.openings if s != OPPOSITE[exit])       # on through the next region
        further = PAPER.neighbours(across)[side]
        world.reset(navmem.entry_pose(world, further, OPPOSITE[side], np.random.default_rng(0)))
        return navmem.Activation(b.name, region.label, entry, exit, 5, 1.0, 0, "right_region")

    monkeypatch.setattr(navmem, "run_activation", skip_one)
    classes = navmem.classes_of_region(PAPER)
    c = navmem.Coordinator(PAPER, moving_robot(PAPER), GroundTruthPerception(), seed=0,
                           confusion=np.ones((len(classes), len(classes))))
    task = c.navigate(start=6, target=5, known=True, entry="W", rng=np.random.default_rng(0))
    assert task.stopped and not task.success and task.activations == 1 and task.restarts == 0
    assert c.belief.most_likely()[0].label == "5" and c.world.region.label != "5"
    monkeypatch.setattr(navmem, "run_activation", teleporting(PAPER))       # the same task, driven truly
    task = c.navigate(start=6, target=5, known=True, entry="W", rng=np.random.default_rng(0))
    assert task.stopped and task.success and c.world.region.label == "5"


def test_a_belief_no_place_fits_starts_again_from_uniform_and_the_task_says_so(monkeypatch):
    # Odometry that always says "straight on": from the known curve 1 (no straight on) no place fits
    # the move. The belief starts again from uniform, looks, and the task counts the restart.
    monkeypatch.setattr(navmem, "run_activation", teleporting(PAPER))
    c = navmem.Coordinator(PAPER, moving_robot(PAPER), GroundTruthPerception(), seed=0,
                           settings=CoordinatorSettings(max_activations=1))
    monkeypatch.setattr(c, "exit_by", lambda entered, facing_in, crossed: "straight")
    trace = traced(c)
    task = c.navigate(start=1, target=12, known=True, entry="N", rng=np.random.default_rng(0))
    assert task.restarts == 1 and not task.stopped and not task.success
    names = [n for n, _ in trace]
    assert names[:3] == ["reset", "reset", "update"]               # told, then collapsed, then looked
    assert np.count_nonzero(trace[1][1]) == len(navmem.places(PAPER))


def test_where_no_look_and_move_tells_the_places_apart_it_never_stops_and_times_out(monkeypatch):
    tmaze = navmem.load_map("tmaze")
    monkeypatch.setattr(navmem, "run_activation", teleporting(tmaze))
    c = navmem.Coordinator(tmaze, moving_robot(tmaze), GroundTruthPerception(), seed=0,
                           settings=CoordinatorSettings(max_activations=15))
    task = c.navigate(start=3, target=7, known=False, entry="E", rng=np.random.default_rng(0))
    assert not task.stopped and not task.success and task.activations == 15 and task.localised is None
    assert c.belief.most_likely()[2] < 0.95


def test_the_memoryless_upper_level_acts_on_its_last_look_and_the_compass_one_moves_by_sides(monkeypatch):
    monkeypatch.setattr(navmem, "run_activation", teleporting(PAPER))
    out = {}
    for name, settings in (("belief", CoordinatorSettings()), ("memoryless", CoordinatorSettings(memory=False)),
                           ("compass", CoordinatorSettings(compass=True))):
        c = navmem.Coordinator(PAPER, moving_robot(PAPER), GroundTruthPerception(), seed=0, settings=settings)
        trace = traced(c)
        out[name] = (c.navigate(start=6, target=9, known=False, entry="W", rng=np.random.default_rng(2)), trace)
        assert c.belief.exits == (tuple("NESW") if name == "compass" else navmem.RELATIVE_EXITS)
    L = navmem.Coordinator(PAPER, moving_robot(PAPER), GroundTruthPerception()).observation
    looks = [p for name, p in out["memoryless"][1] if name == "update"]
    for p in looks:                 # after every look: one look's belief, uniform over the places of that class
        assert any(np.allclose(p, row / row.sum(), atol=1e-12, rtol=0) for row in L)
    assert len(looks) == out["memoryless"][0].activations + 1
    assert "predict" not in [n for n, _ in out["memoryless"][1]]
    assert out["belief"][0].success and out["compass"][0].success
    assert out["compass"][0].localised <= out["belief"][0].localised


@pytest.mark.parametrize("field, value, message", [
    ("compass", 1, "CoordinatorSettings.compass = 1 is not a switch"),
    ("memory", "no", "CoordinatorSettings.memory = 'no' is not a switch"),
    ("certain", 1.5, "CoordinatorSettings.certain = 1.5 is out of range")])
def test_the_upper_levels_options_are_checked(field, value, message):
    with pytest.raises(NavmemError, match=message):
        CoordinatorSettings(**{field: value})
    c = navmem.Coordinator(PAPER, moving_robot(PAPER), GroundTruthPerception(), seed=0)
    with pytest.raises(NavmemError, match="square_up: aim nan is not a heading"):
        c.square_up(float("nan"))


def test_learning_from_a_belief_in_a_loop_the_target_cannot_be_reached_from_is_no_error(monkeypatch):
    # Two separate alike loops: from an unknown start in the second, the belief's most likely place may
    # be in the first, from which no route reaches the target. The upper level learns with no gain then.
    twins = navmem.parse_map("┌┐┌┐\n└┘└┘\n\npalettes:\n* sand\n", name="twins")
    monkeypatch.setattr(navmem, "run_activation", teleporting(twins))
    c = navmem.Coordinator(twins, moving_robot(twins), GroundTruthPerception(), seed=0,
                           settings=CoordinatorSettings(max_activations=4))
    trace = traced(c)
    task = c.navigate(start="3", target="4", known=False, learn=True, rng=np.random.default_rng(0))
    believed = {c.belief.places[int(np.argmax(p))][0] for _, p in trace}
    assert task.activations == 4 and not task.stopped and believed - set(twins.hops("4"))    # the case was met
