"""Activations of behaviours: sides, scenarios, start poses, rewards and the learner's bookkeeping."""
import math

import numpy as np
import pytest

import navmem
from navmem import (BehaviourRegistry, BehaviourSettings, Perception, World, behaviour_fits, entry_pose,
                    new_q_table, relative_side, run_activation, scenarios)

REGISTRY = BehaviourRegistry.discover()
PAPER = navmem.load_map("paper")
PLAIN = BehaviourSettings(hold=1, loop_breaker=0)      # the bare mechanics: one action_repeat a decision, plain greedy


def test_relative_sides_by_hand():
    # Coming in by the west side, the robot travels east: north is on its left.
    assert [relative_side("W", s) for s in "ENSW"] == ["straight", "left", "right", "back"]
    assert [relative_side("N", s) for s in "SEWN"] == ["straight", "left", "right", "back"]


def test_every_behaviour_applies_somewhere_on_the_papers_map_and_each_crossing_once():
    counts = {b.name: len(scenarios(PAPER, b)) for b in REGISTRY}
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
        assert abs(navmem._wrap(p.theta)) < math.radians(60)       # heading east, give or take


class Fixed:
    """A policy table that always prefers one action."""

    def __init__(self, b, action):
        self.q = new_q_table(b, Perception.n_views, 8)
        self.q[..., navmem.ACTION_NAMES.index(action)] = 1.0


def test_driving_straight_through_a_corridor_is_rewarded_as_the_right_region():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(1.95, 4.5, 0.0))                    # corridor 6, by its west side, heading east
    act = run_activation(world, b, Fixed(b, "forward").q, Perception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "right_region" and act.contacts == 0
    r = b.rewards
    travelled = 3.6 - 1.95                                         # to the door at x = 3.6 m, and a little past
    expected = act.steps * r["step"] + r["progress"] * travelled + r["right_region"]
    assert act.reward == pytest.approx(expected, abs=r["progress"] * 0.13)   # the last decision overshoots the door


def test_turning_back_is_the_wrong_region_and_staying_is_a_timeout():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(1.95, 4.5, math.pi))               # heading west, back into region 7
    act = run_activation(world, b, Fixed(b, "forward").q, Perception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "wrong_region" and act.steps == 2          # 12 cm a decision: 1.83 m, then 1.71 m
    world.reset((2.7, 4.5, 0.0))
    act = run_activation(world, b, Fixed(b, "spin_left").q, Perception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "timeout" and act.steps == b.timeout


def test_a_go_away_ends_when_the_contact_is_released():
    b = REGISTRY["curve_go_away"]
    world = World(PAPER, pose=(0.9, 0.9 - 0.5 + 0.151, -math.pi / 2))   # curve 1, backing onto... facing its south wall
    assert world.class_of_contact == 6
    settings = PLAIN
    act = run_activation(world, b, Fixed(b, "back").q, Perception(), PAPER.region(1), "N", None,
                         np.random.default_rng(0), settings=settings)
    assert act.outcome == "released" and act.steps == settings.release_steps and act.contacts == 0


def test_contacts_are_counted_and_can_end_an_activation():
    b = REGISTRY["cross_corridor"]
    world = World(PAPER, pose=(2.7, 4.5, math.pi / 2))            # facing the north wall, 0.35 m away
    act = run_activation(world, b, Fixed(b, "forward").q, Perception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=PLAIN)
    assert act.outcome == "timeout" and act.contacts > 100
    world.reset((2.7, 4.5, math.pi / 2))
    act = run_activation(world, b, Fixed(b, "forward").q, Perception(), PAPER.region(6), "W", "E",
                         np.random.default_rng(0), settings=BehaviourSettings(hold=1, loop_breaker=0, end_on_contact=True))
    assert act.outcome == "contact" and act.contacts == 1


def test_learning_changes_the_table_and_is_reproducible():
    a = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    b = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    ha, hb = a.learn(300), b.learn(300)
    assert a.q.any() and a.q.tobytes() == b.q.tobytes() and ha == hb
    assert a.iterations >= 300 and sum(x.steps for x in ha) == a.iterations


def test_ground_truth_perception_by_hand():
    world = World(PAPER, pose=(2.7, 4.5, 0.0))                    # corridor 6 facing east: far ahead
    label, view = Perception()(world)
    assert label == "6"
    # Left edge and right edge see the corridor walls (0.5 m across at 30 degrees: 1.0 m, middle),
    # straight ahead is far.
    assert view == 1 * 9 + 2 * 3 + 1
