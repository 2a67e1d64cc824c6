"""The Coordinator: activations of behaviours (sides, scenarios, start poses, rewards, decisions that
hold, the loop breaker, time-outs), a behaviour learning alone (its Dyna model, what it learns, the
rules it keeps), learner files and training interrupted and resumed bit for bit, and the upper level."""
import dataclasses
import math

import numpy as np
import pytest

import navmem
import navmem_lab
from navmem import (
    BehaviourError,
    BehaviourLearner,
    BehaviourRegistry,
    BehaviourSettings,
    DynaModel,
    GroundTruthPerception,
    LearningSettings,
    LoopBreaker,
    NavmemError,
    World,
    behaviour_fits,
    entry_pose,
    new_q_table,
    relative_side,
    run_activation,
    scenarios,
)

REGISTRY = BehaviourRegistry.discover()
PAPER = navmem.load_map("paper")
PLAIN = BehaviourSettings(hold=1, loop_breaker=0)      # the bare mechanics: one action_repeat a decision, plain greedy


# -- activations: sides, scenarios, start poses, rewards --------------------------

def test_relative_sides_by_hand():
    # Coming in by the west side, the robot travels east: north is on its left.
    assert [relative_side("W", s) for s in "ENSW"] == ["straight", "left", "right", "back"]
    assert [relative_side("N", s) for s in "SEWN"] == ["straight", "left", "right", "back"]


def test_every_paper_behaviour_applies_somewhere_on_the_papers_map_and_each_crossing_once():
    counts = {b.name: len(scenarios(PAPER, b)) for b in REGISTRY}
    assert counts.pop("turn_back") == 0                    # beyond the paper: no dead end in its maze
    assert all(counts.values()), counts
    # Corridors: 10 regions x 2 entries. Curves: 5 x 2 entries, one turn each way overall.
    assert counts["cross_corridor"] == 20
    assert counts["curve_turn_left"] + counts["curve_turn_right"] == 10
    # Three-way crossings 7 and 14: each entry has two exits, and exactly one behaviour fits each.
    for reg in (PAPER.region(7), PAPER.region(14)):
        for entry in reg.openings:
            for exit in reg.openings.replace(entry, ""):
                fits = [b.name for b in REGISTRY if behaviour_fits(b, reg, entry, exit)]
                assert len(fits) == 1, (reg.label, entry, exit, fits)
    assert counts["four_way_left"] == counts["four_way_right"] == counts["four_way_straight"] == 4
    assert counts["four_way_go_away"] == 4 and counts["three_way_go_away"] == 6


def test_three_way_walls_by_hand():
    t = PAPER.region(14)                    # ┬ : open E, S, W; its wall is north
    assert t.openings == "ESW"
    assert behaviour_fits(REGISTRY["three_way_stem_left"], t, "S", "W")      # from the stem, wall ahead
    # Travelling west (in by E), north is on the robot's right; travelling east, on its left.
    assert behaviour_fits(REGISTRY["three_way_wall_right_straight"], t, "E", "W")
    assert not behaviour_fits(REGISTRY["three_way_wall_left_straight"], t, "E", "W")
    assert behaviour_fits(REGISTRY["three_way_wall_left_straight"], t, "W", "E")
    assert behaviour_fits(REGISTRY["three_way_wall_left_right"], t, "W", "S")
    assert behaviour_fits(REGISTRY["three_way_wall_right_left"], t, "E", "S")


def test_entry_pose_is_just_inside_heading_in():
    world = World(PAPER, seed=0)
    rng = np.random.default_rng(0)
    reg = PAPER.region(6)                                          # ─ corridor, x from 1.8 to 3.6 m
    for _ in range(50):
        p = entry_pose(world, reg, "W", rng)
        assert PAPER.region_at(p.x, p.y) is reg and 1.8 < p.x < 2.1
        assert abs(navmem.wrap_angle(p.theta)) < math.radians(60)       # heading east, give or take


class Fixed:
    """A policy table that always prefers one action."""

    def __init__(self, b, action):
        self.q = new_q_table(b, GroundTruthPerception.n_views, 8)
        self.q[..., navmem.ACTION_NAMES.index(action)] = 1.0


def test_driving_straight_through_a_corridor_is_rewarded_as_the_right_region():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(1.95, 4.5, 0.0))                    # corridor 6, by its west side, heading east
    act = run_activation(world, b, Fixed(b, "forward").q, GroundTruthPerception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "right_region" and act.contacts == 0
    r = b.rewards
    travelled = 3.6 - 1.95                                         # to the door at x = 3.6 m, and a little past
    expected = act.steps * r["step"] + r["progress"] * travelled + r["right_region"]
    assert act.reward == pytest.approx(expected, abs=r["progress"] * 0.13)   # the last decision overshoots the door


def test_turning_back_is_the_wrong_region_and_staying_is_a_timeout():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(1.95, 4.5, math.pi))               # heading west, back into region 7
    act = run_activation(world, b, Fixed(b, "forward").q, GroundTruthPerception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "wrong_region" and act.steps == 2          # 12 cm a decision: 1.83 m, then 1.71 m
    world.reset((2.7, 4.5, 0.0))
    act = run_activation(world, b, Fixed(b, "spin_left").q, GroundTruthPerception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "timeout" and act.steps == b.timeout


def test_a_go_away_ends_when_the_contact_is_released():
    b = REGISTRY["curve_go_away"]
    world = World(PAPER, pose=(0.9, 0.9 - 0.5 + 0.151, -math.pi / 2))   # curve 1, backing onto... facing its south wall
    assert world.class_of_contact == 6
    settings = PLAIN
    act = run_activation(world, b, Fixed(b, "back").q, GroundTruthPerception(), PAPER.region(1), "N", None,
                         np.random.default_rng(0), settings=settings)
    assert act.outcome == "released" and act.steps == settings.release_steps and act.contacts == 0


def test_contacts_are_counted_and_can_end_an_activation():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(2.7, 4.5, math.pi / 2))            # facing the north wall, 0.35 m away
    act = run_activation(world, b, Fixed(b, "forward").q, GroundTruthPerception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "timeout" and act.contacts > 100
    world.reset((2.7, 4.5, math.pi / 2))
    act = run_activation(world, b, Fixed(b, "forward").q, GroundTruthPerception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=BehaviourSettings(hold=1, loop_breaker=0, end_on_contact=True))
    assert act.outcome == "contact" and act.contacts == 1


def test_ground_truth_perception_by_hand():
    world = World(PAPER, pose=(2.7, 4.5, 0.0))                    # corridor 6 facing east: far ahead
    label, view = GroundTruthPerception()(world)
    assert label == "6"
    # Left edge and right edge see the corridor walls (0.5 m across at 30 degrees: 1.0 m, middle),
    # straight ahead is far.
    assert view == 1 * 9 + 2 * 3 + 1


def test_a_region_counts_as_left_only_after_enough_frames_of_a_neighbour():
    class Flicker(GroundTruthPerception):
        """The true region, except that every third look claims region 12 (a neighbour of 5) or 16 (not one)."""
        def __init__(self, claim):
            super().__init__()
            self.claim, self.n = claim, 0

        def __call__(self, world):
            self.n += 1
            label, view = super().__call__(world)
            return (self.claim if self.n % 3 == 0 else label), view
    b = REGISTRY["four_way_straight"]
    q = new_q_table(b, GroundTruthPerception.n_views, 8)
    q[..., navmem.ACTION_NAMES.index("spin_left")] = 1.0          # stays in region 5, spinning
    plain = BehaviourSettings(hold=1, loop_breaker=0)
    for claim, frames, ends in (("12", 1, True), ("12", 2, False), ("16", 1, False)):
        world = World(PAPER, pose=(4.5, 4.5, 0.0))
        act = run_activation(world, b, q, Flicker(claim), PAPER.region(5), "W", "E", np.random.default_rng(0),
                             settings=dataclasses.replace(plain, region_frames=frames))
        assert (act.outcome != "timeout") == ends, (claim, frames, act.outcome)


def test_a_table_or_a_perception_that_breaks_the_contract_at_run_time_is_named():
    b, m = REGISTRY["cross_corridor"], navmem.load_map("paper")
    world = navmem.World(m, pose=(2.7, 4.5, 0.0))
    rng = np.random.default_rng(0)
    seven = np.zeros((27, 6, 1, 7))                        # a column for an action that does not exist
    with pytest.raises(BehaviourError, match=r"behaviour cross_corridor: its Q-table has shape \(27, 6, 1, 7\), "
                                             r"not .*6 actions\): make it with new_q_table"):
        navmem.run_activation(world, b, seven, navmem.GroundTruthPerception(), m.region(6), "W", "E", rng)
    with pytest.raises(BehaviourError, match="its Q-table has shape None"):
        navmem.run_activation(world, b, [[0.0]], navmem.GroundTruthPerception(), m.region(6), "W", "E", rng)

    class Liar(navmem.GroundTruthPerception):
        def __call__(self, world):
            return "6", 27                                 # one class of view past the table
    q = navmem.new_q_table(b, 27, 8)
    with pytest.raises(NavmemError, match=r"behaviour cross_corridor: the perception .* gave \('6', 27\); .* "
                                          r"a class of view from 0 to 26"):
        navmem.run_activation(world, b, q, Liar(), m.region(6), "W", "E", rng)


def fixed(b, action, n_views=GroundTruthPerception.n_views):
    """A policy table that always prefers one action."""
    q = new_q_table(b, n_views, 8)
    q[..., navmem.ACTION_NAMES.index(action)] = 1.0
    return q


# -- the loop breaker ------------------------------------------------------------

def test_loop_breaker_is_greedy_until_a_state_stalls_then_tries_every_action_in_order_of_value():
    rng = np.random.default_rng(0)
    values = [0.0, 3.0, 1.0, 2.0]
    breaker = LoopBreaker(patience=2)
    picks = []
    for _ in range(7):
        a = breaker.choose(values, "s", rng)
        picks.append(a)
        breaker.record("s", a, 0.0)                      # never earns anything
    assert picks == [1, 1, 3, 2, 0, 1, 3]                # best twice, then the others by value, then again
    assert breaker.choose(values, "t", rng) == 1         # another state is still greedy
    rewarded = LoopBreaker(patience=2)
    for _ in range(5):
        rewarded.record("s", 1, 0.5)                     # decisions that earn are no loop
    assert rewarded.choose(values, "s", rng) == 1
    plain = LoopBreaker(patience=0)
    for _ in range(5):
        plain.record("s", 1, 0.0)
    assert plain.choose(values, "s", rng) == 1


def test_a_policy_that_spins_for_ever_is_a_timeout_without_the_loop_breaker_and_escapes_with_it():
    b = REGISTRY["cross_corridor"]
    ends = {}
    for patience in (0, 3):
        world = World(PAPER, pose=(2.7, 4.5, 0.0))
        ends[patience] = run_activation(world, b, fixed(b, "spin_left"), GroundTruthPerception(), PAPER.region(6), "W", "E",
                                        np.random.default_rng(0), settings=BehaviourSettings(loop_breaker=patience))
    assert ends[0].outcome == "timeout" and ends[0].steps == b.timeout
    assert ends[3].outcome != "timeout" and ends[3].steps < 0.6 * b.timeout


def test_the_loop_breaker_is_off_while_learning():
    """Learning breaks loops itself (each pass lowers the values); the breaker is the frozen policy's."""
    b = dataclasses.replace(REGISTRY["cross_corridor"], timeout=40)
    world = World(PAPER, pose=(2.7, 4.5, 0.0))
    q = fixed(b, "spin_left") * 100.0                    # so high that 40 decisions of learning keep it best
    act = run_activation(world, b, q, GroundTruthPerception(), PAPER.region(6), "W", "E", np.random.default_rng(0),
                         learning=LearningSettings(planning_steps=0))
    assert act.outcome == "timeout" and act.steps == 40


# -- decisions hold while nothing changes -----------------------------------------

def test_a_decision_holds_its_action_while_the_state_stays_the_same():
    b = REGISTRY["cross_corridor"]
    steps = {}
    for hold in (1, 4):
        world = World(PAPER, pose=(1.95, 4.5, 0.0))      # corridor 6 heading east: the view stays the same
        act = run_activation(world, b, fixed(b, "forward"), GroundTruthPerception(), PAPER.region(6), "W", "E",
                             np.random.default_rng(0), settings=BehaviourSettings(hold=hold))
        assert act.outcome == "right_region"
        steps[hold] = act.steps
    assert steps[1] == 14                                # 1.65 m to the door in 12 cm decisions
    assert 4 <= steps[4] <= 6                            # up to 48 cm a decision; a change of view cuts one short


def test_a_blind_decision_drives_on_until_it_feels_the_wall():
    b = dataclasses.replace(REGISTRY["curve_turn_left"], timeout=20)
    contacts = {}
    for hold in (1, 100):
        world = World(PAPER, pose=(0.9, 1.65, -math.pi / 2))     # curve 1 by its north side, its south wall 1.1 m ahead
        act = run_activation(world, b, fixed(b, "forward"), GroundTruthPerception(), PAPER.region(1), "N", "E",
                             np.random.default_rng(0), settings=BehaviourSettings(hold=hold, loop_breaker=0))
        assert act.outcome == "timeout"                  # it never turns
        contacts[hold] = act.contacts
    assert contacts[1] == 20 - 9                         # 12 cm a decision: 9 decisions to the wall
    assert contacts[100] == 20                           # one decision to the wall, then at it


# -- time-outs --------------------------------------------------------------------

def test_a_timeout_is_a_truncation_unless_told_otherwise():
    b = dataclasses.replace(REGISTRY["cross_corridor"], timeout=1)
    values = {}
    for terminal in (False, True):
        world = World(PAPER, pose=(2.7, 4.5, 0.0))
        q = fixed(b, "spin_left") * 0.0
        settings = BehaviourSettings(timeout_is_terminal=terminal)
        view = GroundTruthPerception()(world)[1]
        q[:, 0, 0, :] = 2.0                               # every view with no contact is worth 2
        act = run_activation(world, b, q, GroundTruthPerception(), PAPER.region(6), "W", "E", np.random.default_rng(0),
                             learning=LearningSettings(planning_steps=0), epsilon=0.0, settings=settings)
        assert act.outcome == "timeout"
        a = int(np.argmax(q[view, 0, 0] != 2.0))          # the one action that was updated
        values[terminal] = (q[view, 0, 0, a], act.reward)
    # 2 + 0.45 (r + 0.8 * 2 - 2) with r = the progress reward (about 0 for a spin or a short move)
    assert values[False][0] == pytest.approx(2 + 0.45 * (values[False][1] + 1.6 - 2))
    assert values[True][0] == pytest.approx(2 + 0.45 * (values[True][1] - 2))
    assert values[True][1] == pytest.approx(values[False][1] + b.rewards["timeout"])


# -- a behaviour learning alone ---------------------------------------------------

def test_learning_changes_the_table_and_is_reproducible():
    a = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    b = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    ha, hb = a.learn(300), b.learn(300)
    assert a.q.any() and a.q.tobytes() == b.q.tobytes() and ha == hb
    assert a.iterations >= 300 and sum(x.steps for x in ha) == a.iterations


# -- the Dyna model ---------------------------------------------------------------

def test_the_sample_model_keeps_the_last_outcomes_and_plans_from_all_of_them():
    model, rng = DynaModel(keep=2), np.random.default_rng(0)
    for r in (1.0, -10.0, 10.0):                          # the first falls out
        model.learn(0, 0, r, 1, True)
    assert model.outcomes[(0, 0)] == [(-10.0, 1, True), (10.0, 1, True)] and len(model) == 1
    seen = set()
    for _ in range(40):
        q = np.zeros((2, 1))
        model.plan(q, 1, 1.0, 0.8, rng)                    # alpha 1: q becomes the outcome drawn
        seen.add(float(q[0, 0]))
    assert seen == {-10.0, 10.0}
    last = DynaModel()                                     # keep = 1: Dyna-Q's last-outcome model
    last.learn(0, 0, 1.0, 1, True)
    last.learn(0, 0, -10.0, 1, True)
    q = np.zeros((2, 1))
    last.plan(q, 3, 1.0, 0.8, rng)
    assert q[0, 0] == -10.0
    with pytest.raises(navmem.NavmemError, match="DynaModel.keep = 0 is out of range"):
        DynaModel(keep=0)


# -- what the behaviours learn ----------------------------------------------------

def success(learner, n, ok="right_region"):
    return sum(a.outcome == ok for a in learner.test(n, seed=100)) / n


def test_crossings_see_and_remember_curves_are_blind():
    for b in REGISTRY:
        if b.exit == "away" or b.region_kinds in (("curve",), ("dead_end",)):
            assert b.inputs == navmem.BLIND, b.name
        elif b.region_kinds == ("corridor",):
            assert b.inputs == navmem.SIGHT
        else:
            assert b.inputs == navmem.SIGHT_AND_MEMORY, b.name


def test_cross_corridor_learns_on_the_loop_map_and_its_late_rewards_beat_its_first_twenty():
    learner = BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=0)
    history = learner.learn(2000)
    first, late = np.mean([a.reward for a in history[:20]]), np.mean([a.reward for a in history[-20:]])
    assert first < 0 < late and late > first + 5
    assert success(learner, 20) >= 0.9


def learned(name, seed, decisions):
    learner = BehaviourLearner(PAPER, REGISTRY[name], seed=seed)
    learner.learn(decisions)
    return learner


def test_turn_right_learns_more_slowly_than_cross_corridor():
    """After 2000 decisions the greedy policy of cross corridor, which sees, succeeds more often than
    that of turn right, which is blind (seeds 0-2: 1.0 against 0.8)."""
    rates = {name: np.mean([success(learned(name, seed, 2000), 20) for seed in range(3)])
             for name in ("cross_corridor", "curve_turn_right")}
    assert rates["cross_corridor"] >= 0.9 and rates["curve_turn_right"] < rates["cross_corridor"] - 0.1


def test_a_three_way_turn_needs_its_eyes():
    """Entering beside the wall, "forward until a wall, then turn" drives out straight ahead."""
    b = REGISTRY["three_way_wall_left_right"]
    blind = dataclasses.replace(b, inputs=navmem.BLIND)
    learner = BehaviourLearner(PAPER, blind, seed=0)
    q = learner.q
    q[..., navmem.ACTION_NAMES.index("forward")] = 1.0
    q[:, 1:, 0, navmem.ACTION_NAMES.index("spin_right")] = 2.0       # a contact at the start: turn right
    q[:, :, 7, navmem.ACTION_NAMES.index("spin_right")] = 2.0        # keep turning until a quarter
    assert success(learner, 20) <= 0.2


def test_pim_perception_gives_the_true_region_the_pims_class_of_view_and_its_class_of_region():
    pim = navmem_lab.train_pim("paper", seed=3, data=navmem_lab.PIMDataSettings(per_region=12, test_per_region=4),
                               region=navmem.RegionSettings(layer1_per_class=2, layer2_per_class=2, placement_epochs=3),
                               view=navmem.ViewSettings(n_classes=5))
    truth, camera = navmem.PIMPerception(pim), navmem.PIMPerception(pim, region="pim")
    assert truth.n_views == 5 and not truth.ground_truth
    world = World(PAPER, seed=0)
    for _ in range(10):
        world.reset()
        label, view = truth(world)
        assert label == world.region.label == camera(world)[0]     # the label: always the simulator's
        seen = pim.classify_view(world.see())
        assert view == camera(world)[1] == seen[1]
        side = world.region.openings[0]
        assert camera.class_of_region(world, side) == seen[0] in pim.classes     # the Region Classifier's
        assert truth.class_of_region(world, side) == navmem.class_of_region(PAPER, world.region, side)
    world.cameras.render = None                       # a blind behaviour's region needs no picture
    assert truth.region_of(world) == world.region.label
    with pytest.raises(navmem.NavmemError, match="PIMPerception.region = 'both' is not one of"):
        navmem.PIMPerception(pim, region="both")


# -- the rules kept ----------------------------------------------------------------


# -- learner files; training interrupted (Ctrl-C, or killed) and resumed, bit for bit ---


def test_a_learner_stopped_by_ctrl_c_between_activations_is_whole():
    learner = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=2)

    def stop(done, goal):
        if done > 100:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        learner.learn(500, progress=stop)
    assert sum(a.steps for a in learner.history) == learner.iterations > 100


# -- the upper level --------------------------------------------------------------

@pytest.fixture(scope="module")
def coordinator():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY
                if navmem.scenarios(PAPER, b)}   # untrained tables
    return navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0)


def test_the_route_is_the_upper_levels_a_priori_knowledge(coordinator):
    c, m = coordinator, PAPER
    for reg in m.regions:
        for entry in reg.openings:
            for target in m.regions:
                if target is reg:
                    continue
                options = c.choices(reg, entry)
                state = (reg.index, "NESW".index(entry), target.index)
                best = max(options, key=lambda o: c.q[state][o[0]])
                hops = m.hops(target.label)
                nxt = m.neighbours(reg)[best[2]]
                route_exit = min(reg.openings, key=lambda side: hops[m.neighbours(reg)[side].label])
                if route_exit != entry:                            # the route does not go back out
                    assert c.q[state][best[0]] == c.settings.prior, (reg.label, entry, target.label)
                    assert hops[nxt.label] == hops[reg.label] - 1, (reg.label, entry, target.label)
                else:              # no behaviour leaves by its entry: the shortest route it can drive
                    assert c.q[state][best[0]] == c.settings.prior, (reg.label, entry, target.label)
                    after = c.route_length(nxt.label, navmem.OPPOSITE_SIDE[best[2]], target.label)
                    drive = c.route_length(reg.label, entry, target.label)
                    assert after == drive - 1 and drive >= hops[reg.label], (reg.label, entry, target.label)


def test_choices_are_the_behaviours_that_fit(coordinator):
    five = PAPER.region(5)
    names = {(b.name, exit) for _, b, exit in coordinator.choices(five, "W")}
    assert names == {("four_way_left", "N"), ("four_way_right", "S"), ("four_way_straight", "E")}
    seven = PAPER.region(7)                                     # ├ open N, E, S: its wall is west
    names = {(b.name, exit) for _, b, exit in coordinator.choices(seven, "E")}
    assert names == {("three_way_stem_right", "N"), ("three_way_stem_left", "S")}


def test_while_the_belief_is_spread_it_runs_the_information_move_and_once_certain_the_route():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if navmem.scenarios(PAPER, b)}
    where = navmem.places(PAPER)
    seeking = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0)
    routing = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0,
                                 settings=navmem.CoordinatorSettings(seek=False))
    five, target = PAPER.region(5), PAPER.region(9)
    # spread over the four-way entered from the west and the corridors 6 and 12 entered from the west
    spread = np.zeros(len(where))
    for place, p in ((("5", "W"), 0.5), (("6", "W"), 0.25), (("12", "W"), 0.25)):
        spread[where.index(place)] = p
    table = navmem.place_moves(PAPER)                  # the moves relative to facing in: no compass
    exits = [relative_side("W", exit) for _, _, exit in seeking.choices(five, "W")]
    moves = {exit: table[:, navmem.RELATIVE_EXITS.index(exit)] for exit in exits}
    best = navmem.information_move(spread, moves, seeking.observation)
    route = routing.route_exit(five, target)
    assert navmem.exit_side("W", best) != route          # the case tells the two choices apart
    rng = np.random.default_rng(0)
    for c in (seeking, routing):
        c.world.reset((*five.centre, 0.0))
        c.belief.p = spread.copy()
    assert relative_side("W", seeking._pick(five, "W", target, False, rng)[2]) == best
    assert routing._pick(five, "W", target, False, rng)[2] == route
    seeking.belief.reset(5, "W")                                         # certain: the route again
    assert seeking._pick(five, "W", target, False, rng)[2] == route


def test_one_scripted_activation_is_an_smdp_update_from_belief_to_belief(monkeypatch):
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY
                if navmem.scenarios(PAPER, b)}
    s = navmem.CoordinatorSettings(max_activations=1)
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), settings=s, seed=3)

    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):
        nxt = PAPER.neighbours(region)[exit]
        world.reset((*nxt.centre, 0.0))                          # 7 decisions later, in the next region
        return navmem.Activation(b.name, region.label, entry, exit, 7, 1.0, 0, "right_region")
    monkeypatch.setattr(navmem, "run_activation", scripted)
    before = c.q.copy()
    task = c.navigate(start=6, target=12, learn=True, rng=np.random.default_rng(0))
    changed = [tuple(i) for i in np.argwhere(c.q != before)]
    assert len(changed) == 1 and task.activations == 1
    (r, e, t, k) = changed[0]
    assert PAPER.regions[r].label == "6" and PAPER.regions[t].label == "12"
    b = c.behaviours[k]
    exit = next(x for x in PAPER.region(6).openings if behaviour_fits(b, PAPER.region(6), "NESW"[e], x))
    now = PAPER.neighbours(PAPER.region(6))[exit]
    hops = PAPER.hops("12")
    reward = s.closer * (hops["6"] - hops[now.label])
    back = next(x for x, n in PAPER.neighbours(now).items() if n.label == "6")
    best_next = before[now.index, "NESW".index(back), t].max()
    expected = before[r, e, t, k] + 0.45 * (s.gamma ** 6 * reward + s.gamma ** 7 * best_next - before[r, e, t, k])
    assert c.q[r, e, t, k] == pytest.approx(expected)


def test_a_navigation_task_is_recorded_and_upper_learning_touches_only_what_it_tried():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY
                if navmem.scenarios(PAPER, b)}
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=3,
                           settings=navmem.CoordinatorSettings(max_activations=3))
    before = c.q.copy()
    task = c.navigate(start=6, target=12, learn=True)
    assert task.start == "6" and task.target == "12" and task.activations <= 3 and len(task.route) == task.activations
    changed = np.argwhere(c.q != before)
    assert len(changed) <= task.activations
    assert c.tasks == [task]


def test_the_coordinator_needs_every_behaviour():
    with pytest.raises(navmem.NavmemError, match="missing: cross_corridor"):
        navmem.Coordinator(PAPER, {}, GroundTruthPerception())


def test_a_behaviour_learns_by_the_reward_set_its_settings_name():
    b = navmem.behaviour_registry()["cross_corridor"]
    totals = {}
    for name in ("default", "paper"):
        learner = navmem.BehaviourLearner("paper", b, settings=navmem.BehaviourSettings(rewards=name), seed=4,
                                          learning=navmem.LearningSettings(planning_steps=0))
        learner.learn(300)
        totals[name] = [a.reward for a in learner.history]
    # the paper's set pays only contacts (-1), releases (+0.5) and the region left (+-10): multiples of 0.5
    assert all(2 * r == round(2 * r) for r in totals["paper"])
    assert not all(2 * r == round(2 * r) for r in totals["default"])      # +2 a metre of progress
    with pytest.raises(navmem.NavmemError, match="rewards = 'sparse' is not one of 'default', 'paper'"):
        navmem.BehaviourSettings(rewards="sparse")


def test_entry_behind_is_the_opening_behind_the_robot():
    eighteen, seven = PAPER.region(18), PAPER.region(7)              # a N-S corridor; ├ open N, E, S
    assert navmem.entry_behind(eighteen, math.pi / 2, "N") == "S"     # facing north: came in from the south
    assert navmem.entry_behind(eighteen, -math.pi / 2 + 0.3, "S") == "N"
    assert navmem.entry_behind(seven, 0.1, "S") == "S"                # facing east, behind it the wall: kept


def test_a_go_away_that_backs_into_the_corridor_does_not_ping_pong(monkeypatch):
    # In crossing 7 on the way north to 9, the robot ends touching a wall; the three-way go-away backs it
    # into corridor 18, facing 7 again. The next activation must head back north into 7 (entry S of 18),
    # not south to 1: taking the crossed side N as the entry hid the way back.
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY
                if navmem.scenarios(PAPER, b)}
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=1,
                           settings=navmem.CoordinatorSettings(max_activations=3))
    ran = []

    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):
        ran.append((b.name, region.label, entry, exit))
        if len(ran) == 1:                                             # a crossing behaviour that hits a wall
            world.reset(navmem.wall_pose(world, region, rng))
            return navmem.Activation(b.name, region.label, entry, exit, 9, -1.0, 1, "timeout")
        if len(ran) == 2:                                             # the go-away backs across the border
            x, y = PAPER.region(18).centre
            world.reset((x, y, math.pi / 2))
            return navmem.Activation(b.name, region.label, entry, exit, 4, 0.5, 1, "released")
        return navmem.Activation(b.name, region.label, entry, exit, 5, 0.0, 0, "timeout")
    monkeypatch.setattr(navmem, "run_activation", scripted)
    c.navigate(start=7, target=9, entry="S", rng=np.random.default_rng(0))
    assert ran[0][1:] == ("7", "S", "N") and ran[1][0] == "three_way_go_away"
    assert ran[2] == ("cross_corridor", "18", "S", "N")              # back towards 7, on the route


# -- dead ends: turn_back, the sixteenth behaviour (beyond the paper) ------------------

DEAD = navmem.parse_map("[-T-]\n..u..")       # dead ends 1 (E), 5 (W) and 6 (N, below the crossing 3)


def test_turn_back_fits_only_the_way_it_came_in_and_no_other_behaviour_does():
    back, cross = REGISTRY["turn_back"], REGISTRY["cross_corridor"]
    one = DEAD.region(1)
    assert not behaviour_fits(cross, DEAD.region(2), "W", "W")             # the others never leave by their entry
    assert behaviour_fits(back, one, "E", "E") and relative_side("E", "E") == "back"
    assert not behaviour_fits(back, DEAD.region(2), "W", "W")              # a corridor: no turning back
    assert [(r.label, e, x) for r, e, x in scenarios(DEAD, back)] == [("1", "E", "E"), ("5", "W", "W"),
                                                                        ("6", "N", "N")]
    assert all(x != e for b in REGISTRY if b.exit != "back" for _, e, x in scenarios(DEAD, b))
    assert not scenarios(PAPER, back)                                        # the paper's maze has no dead end


def test_turn_back_learns_to_face_about_and_leave_a_dead_end():
    learner = navmem.train_behaviour(DEAD, REGISTRY["turn_back"], 1500, seed=0)
    untrained = BehaviourLearner(DEAD, REGISTRY["turn_back"], seed=0)
    learned, blind_luck = learner.test(20, seed=100), untrained.test(20, seed=100)
    assert all(a.outcome == "right_region" for a in learned)        # one way out: even luck finds it, slowly
    assert np.mean([a.steps for a in learned]) <= 8 < 20 <= np.mean([a.steps for a in blind_luck])
    assert "back" not in learner.behaviour.actions                   # it faces about: no reversing out
    region, entry, exit = scenarios(DEAD, learner.behaviour)[0]
    learner.world.reset(entry_pose(learner.world, region, entry, np.random.default_rng(3)))
    run_activation(learner.world, learner.behaviour, learner.q, learner.perceive, region, entry, exit,
                   np.random.default_rng(3))
    assert learner.world.region.label == "2" and math.cos(learner.world.pose.theta) > 0.5    # heading east, out


def test_the_coordinator_turns_back_out_of_a_dead_end_and_the_belief_follows(monkeypatch):
    learners = {b.name: BehaviourLearner(DEAD, b, seed=0) for b in REGISTRY if scenarios(DEAD, b)}
    c = navmem.Coordinator(DEAD, learners, GroundTruthPerception(), seed=0,
                           settings=navmem.CoordinatorSettings(max_activations=3))
    assert [(b.name, x) for _, b, x in c.choices(DEAD.region(1), "E")] == [("turn_back", "E")]
    k = c.behaviours.index(REGISTRY["turn_back"])
    assert c.q[c._state(DEAD.region(1), "E", DEAD.region(6))][k] == c.settings.prior    # the route's behaviour
    ran = []

    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):       # every activation does its job
        ran.append((b.name, region.label, entry, exit))
        across = DEAD.neighbours(region)[exit]
        world.reset(navmem.entry_pose(world, across, DEAD.side_towards(across, region), rng))
        return navmem.Activation(b.name, region.label, entry, exit, 5, 10.0, 0, "right_region")
    monkeypatch.setattr(navmem, "run_activation", scripted)
    task = c.navigate(start=1, target=3, entry="E", rng=np.random.default_rng(0))
    assert ran == [("turn_back", "1", "E", "E"), ("cross_corridor", "2", "W", "E")]
    assert task.success and task.regions == 2
    assert c.belief.most_likely()[:2] == (DEAD.region(3), "W")


def test_a_contact_the_robot_arrives_with_is_the_crossing_behaviours_a_timeout_against_a_wall_the_go_aways(
        monkeypatch):
    # Corridor 2 east into curve 3 (open N, W): cross corridor arrives touching a wall. Backing out by the
    # curve's go-away would face 3 from 2 again (curves ping-ponged so on the maze): the curve's own turn
    # runs. Only a contact the activation ends with in its own region (a time-out) calls the go-away.
    learners = {b.name: BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if scenarios(PAPER, b)}
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0,
                           settings=navmem.CoordinatorSettings(max_activations=3))
    ran = []

    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):
        ran.append(b.name)
        world.reset(navmem.wall_pose(world, PAPER.region(3), rng))        # in curve 3, touching a wall
        return navmem.Activation(b.name, region.label, entry, exit, 5, 0.0, 1,
                                 "right_region" if len(ran) == 1 else "timeout")
    monkeypatch.setattr(navmem, "run_activation", scripted)
    c.navigate(start=2, target=4, entry="W", rng=np.random.default_rng(0))
    assert ran == ["cross_corridor", "curve_turn_left", "curve_go_away"]


def test_square_up_faces_the_nearest_wall_axis_without_moving():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if navmem.scenarios(PAPER, b)}
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0)
    x, y = PAPER.region(5).centre
    for theta, side in ((0.3, "E"), (-0.3, "E"), (0.78, "E"), (0.8, "N"), (2.0, "N"), (-2.9, "W"), (-1.2, "S")):
        c.world.reset((x, y, theta))
        steps = c.square_up()
        off = navmem.wrap_angle(c.world.pose.theta - navmem.SIDE_HEADING[side])
        assert abs(off) <= math.radians(3.5) and c.world.pose[:2] == (x, y), (theta, side)
        assert steps == round(abs(navmem.wrap_angle(navmem.SIDE_HEADING[side] - theta)) / math.radians(6.9)), theta
    assert c.square_up() == 0                                  # already square: no step
    with pytest.raises(NavmemError, match="square_up: aim 'X' is not a heading in radians"):
        c.square_up("X")
    for bad in ("", "EW"):
        with pytest.raises(NavmemError, match="region 5 has no opening"):
            c.navigate(start=5, target=6, entry=bad)
    with pytest.raises(NavmemError, match="CoordinatorSettings.face_in = 1 is not a switch"):
        navmem.CoordinatorSettings(face_in=1)
    with pytest.raises(NavmemError, match="region_look.*'facing_in', 'past_border'"):
        navmem.CoordinatorSettings(region_look="around")


@pytest.mark.parametrize("face_in", [True, False])
def test_an_unknown_start_looks_squared_up_with_face_in_and_a_known_start_does_not_turn(monkeypatch, face_in):
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if navmem.scenarios(PAPER, b)}
    s = navmem.CoordinatorSettings(max_activations=1, face_in=face_in)
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), settings=s, seed=0)
    looks, starts = [], []

    def look(self, world, entry):
        looks.append(world.pose.theta)
        return navmem.class_of_region(world.map, world.region, entry)

    def stay(world, b, q, perceive, region, entry, exit, rng, **kw):   # the activation's start pose; no move
        starts.append(world.pose)
        return navmem.Activation(b.name, region.label, entry, exit, 1, 0.0, 0, "timeout")

    monkeypatch.setattr(GroundTruthPerception, "class_of_region", look)
    monkeypatch.setattr(navmem, "run_activation", stay)
    offs = []
    for seed in range(8):                                  # start headings N(0, 15 degrees) off straight in
        for known in (True, False):
            looks.clear()
            c.navigate(start=6, target=12, known=known, rng=np.random.default_rng(seed), entry="W")
        offs.append(abs(navmem.wrap_angle(looks[0])))           # entered from the west: straight in is east, 0
        assert abs(navmem.wrap_angle(starts[-1].theta)) == offs[-1]           # it runs from where it looked
        assert starts[-2][:2] == starts[-1][:2]                          # the same start, not moved
    squared = [off <= math.radians(3.5) for off in offs]
    assert all(squared) if face_in else not all(squared)
    known_offs = [abs(navmem.wrap_angle(p.theta)) for p in starts[::2]]       # a known start does not look: as placed
    assert not all(off <= math.radians(3.5) for off in known_offs)


@pytest.mark.parametrize("look, hand_over, squared", [("past_border", math.radians(30), True),
                                                       ("past_border", math.pi, False),
                                                       ("facing_in", math.pi, True)])   # it looked squared up
def test_a_crossing_behaviour_is_handed_the_robot_facing_in_past_a_border(monkeypatch, look, hand_over, squared):
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if navmem.scenarios(PAPER, b)}
    s = navmem.CoordinatorSettings(max_activations=3, hand_over=hand_over, region_look=look)
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), settings=s, seed=0)
    starts = []

    def scripted(world, b, q, perceive, region, entry, exit, rng, **kw):
        starts.append((region.label, world.pose))
        nxt = PAPER.neighbours(region)[exit]                  # into the next region, still turning: 60 deg off
        heading = navmem.SIDE_HEADING[exit] + math.radians(60)
        world.reset((*nxt.centre, heading))
        return navmem.Activation(b.name, region.label, entry, exit, 7, 1.0, 0, "right_region")

    monkeypatch.setattr(navmem, "run_activation", scripted)
    task = c.navigate(start=6, target=12, known=True, rng=np.random.default_rng(0), entry="W")
    assert [label for label, _ in starts] == ["6", "5"] and task.success
    off = abs(navmem.wrap_angle(starts[1][1].theta - navmem.SIDE_HEADING["E"]))     # came into 5 from the west
    assert (off <= math.radians(3.5)) == squared and (off == pytest.approx(math.radians(60))) != squared
    assert starts[1][1][:2] == PAPER.region(5).centre                           # turned where it stood
    assert abs(navmem.wrap_angle(starts[0][1].theta)) < math.radians(45)              # the start: not turned
    with pytest.raises(NavmemError, match="CoordinatorSettings.hand_over = -0.1 is out of range"):
        navmem.CoordinatorSettings(hand_over=-0.1)


def test_the_a_priori_route_is_the_shortest_the_behaviours_can_drive():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY if navmem.scenarios(PAPER, b)}
    c = navmem.Coordinator(PAPER, learners, GroundTruthPerception(), seed=0)
    opposite = {"N": "S", "S": "N", "E": "W", "W": "E"}

    def slow(start, entry, target):                     # breadth first over (region, side entered by), no U-turn
        frontier, seen, depth = [(start, entry)], {(start, entry)}, 0
        while frontier:
            if any(label == target for label, _ in frontier):
                return depth
            nxt = []
            for label, side in frontier:
                for exit, there in PAPER.neighbours(label).items():
                    place = (there.label, opposite[exit])
                    if exit != side and place not in seen:
                        seen.add(place)
                        nxt.append(place)
            frontier, depth = nxt, depth + 1
        return None

    for label, entry in navmem.places(PAPER):
        for target in ("1", "9", "14", "16"):
            assert c.route_length(label, entry, target) == slow(label, entry, target), (label, entry, target)
    assert c.route_length(15, "W", 14) == 7 and c.route_length(15, "E", 14) == 1
    fifteen, fourteen = PAPER.region(15), PAPER.region(14)
    assert c.route_exit(fifteen, fourteen) == "W"                       # over the regions: back the way it came
    assert c.route_exit(fifteen, fourteen, "W") == "E"                  # what it can drive: on round the loop
    k = next(k for k, b, exit in c.choices(fifteen, "W") if exit == "E")
    assert c.q[fifteen.index, "NESW".index("W"), fourteen.index, k] == c.settings.prior
    with pytest.raises(NavmemError, match="region 15 cannot be entered by side 'N'"):
        c.route_length(15, "N", 14)
    for bad in ("", "EW", 5, None):                 # not one side: openings is a string, "" and "EW" are in it
        with pytest.raises(NavmemError, match="region 15 cannot be entered by side"):
            c.route_length(15, bad, 14)
