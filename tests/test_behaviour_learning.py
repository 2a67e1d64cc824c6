"""What makes the behaviours learn: decisions that hold until the state changes, the test
policy's loop breaker, time-outs as truncations, a sample Dyna model, and what is learned."""
import dataclasses
import math

import numpy as np
import pytest

import navmem
from navmem import BehaviourLearner, BehaviourRegistry, BehaviourSettings, DynaModel, LearningSettings, LoopBreaker, GroundTruthPerception, World, new_q_table, run_activation

REGISTRY = BehaviourRegistry.discover()
PAPER = navmem.load_map("paper")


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
    assert ends[3].outcome != "timeout" and ends[3].steps < b.timeout / 2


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
        if b.exit == "away" or b.region_kinds == ("curve",):
            assert b.inputs == navmem.BLIND, b.name
        elif b.region_kinds == ("corridor",):
            assert b.inputs == navmem.SIGHT
        else:
            assert b.inputs == navmem.SIGHT_AND_MEMORY, b.name


def test_cross_corridor_learns_on_the_loop_map_and_its_late_rewards_beat_its_first_twenty():
    learner = BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=0)
    history = learner.learn(2000)
    first, late = np.mean([a.reward for a in history[:20]]), np.mean([a.reward for a in history[-20:]])
    assert first < 0 < late and late > first + 10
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


def test_pim_perception_gives_the_true_region_and_the_pims_class_of_view():
    pim = navmem.train_pim("paper", seed=3, data=navmem.PIMDataSettings(per_region=12, test_per_region=4),
                           region=navmem.RegionSettings(layer1_per_class=2, layer2_per_class=2, placement_epochs=3),
                           view=navmem.ViewSettings(n_classes=5))
    truth, camera = navmem.PIMPerception(pim), navmem.PIMPerception(pim, region="pim")
    assert truth.n_views == 5 and not truth.ground_truth
    world = World(PAPER, seed=0)
    for _ in range(10):
        world.reset()
        label, view = truth(world)
        assert label == world.region.label
        assert camera(world) == pim.classify_view(world.see())
        assert view == camera(world)[1]
    world.cameras.render = None                       # a blind behaviour's region needs no picture
    assert truth.region_of(world) == world.region.label
    with pytest.raises(navmem.NavmemError, match="PIMPerception.region = 'both' is not one of"):
        navmem.PIMPerception(pim, region="both")


# -- the rules kept ----------------------------------------------------------------

def test_keep_best_keeps_the_best_validated_table_and_leaves_learning_as_it_was(tmp_path):
    b = REGISTRY["four_way_left"]
    plain = navmem.train_behaviour("paper", b, 900, seed=2, every=300)
    ck = tmp_path / "kept.npz"
    kept = navmem.train_behaviour("paper", b, 900, seed=2, every=300, keep_best=6, checkpoint=ck)
    live = navmem.load_learner(ck)
    np.testing.assert_array_equal(live.live_q, plain.q)         # validation does not disturb learning
    np.testing.assert_array_equal(live.q, kept.q)               # a loaded learner acts by the kept table
    assert live.history == plain.history
    # The kept table is one of the three checkpoints' and scores what its validation said.
    scores, ends = [], []
    for n in (300, 600, 900):
        at = navmem.train_behaviour("paper", b, n, seed=2, every=300)
        ends.append(at.iterations)                                  # an activation runs to its end
        scores.append(at.success_rate(6, seed=[2, 17, at.iterations]))
        if at.iterations == kept.kept["iterations"]:
            np.testing.assert_array_equal(kept.q, at.q)
    assert kept.kept["score"] == max(scores)
    assert kept.kept["iterations"] == ends[max(i for i, v in enumerate(scores) if v == max(scores))]
    np.testing.assert_array_equal(kept.q, kept.kept["q"])
    again = navmem.load_learner(ck)
    assert again.kept["score"] == kept.kept["score"] and again.kept["iterations"] == kept.kept["iterations"]
    np.testing.assert_array_equal(again.kept["q"], kept.q)
    resumed = navmem.train_behaviour("paper", b, 900, seed=2, every=300, keep_best=6, checkpoint=ck)
    np.testing.assert_array_equal(resumed.q, kept.q)               # a finished run resumes to the same rules


def test_a_learner_acting_by_its_kept_table_learns_on_from_its_live_one(tmp_path):
    b = REGISTRY["four_way_left"]
    whole = navmem.train_behaviour("paper", b, 900, seed=1, every=300, keep_best=4)
    part = navmem.train_behaviour("paper", b, 600, seed=1, every=300, keep_best=4)
    navmem.save_learner(tmp_path / "part.npz", part)            # saved while acting by its kept table
    resumed = navmem.train_behaviour("paper", b, 900, seed=1, every=300, keep_best=4, checkpoint=tmp_path / "part.npz")
    np.testing.assert_array_equal(resumed.live_q, whole.live_q)
    np.testing.assert_array_equal(resumed.q, whole.q)
    assert resumed.history == whole.history and resumed.kept["iterations"] == whole.kept["iterations"]
    with pytest.raises(navmem.NavmemError, match="keep_best"):
        navmem.train_behaviour("paper", b, 1200, seed=1, every=300, keep_best=0, checkpoint=tmp_path / "part.npz")
