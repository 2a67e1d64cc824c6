"""The learning core and the turned-angle memory, against hand-computed values."""
import math

import numpy as np
import pytest

import navmem
from navmem import (
    DynaModel,
    LearningSettings,
    TurnedAngle,
    choose_action,
    dyna_q_step,
    exploration_rate,
    greedy_action,
    q_update,
    smdp_update,
    turned_angle_class,
)


def test_q_update_by_hand():
    q = np.zeros((2, 2))
    q[1] = [0.0, 2.0]
    assert q_update(q, 0, 1, 1.0, 1, alpha=0.45, gamma=0.8) == pytest.approx(0.45 * (1 + 0.8 * 2))
    assert q_update(q, 0, 1, 1.0, 1, alpha=0.45, gamma=0.8, terminal=True) == pytest.approx(0.45)
    q[0, 0] = 1.0
    assert q_update(q, 0, 0, -1.0, 1, alpha=0.5, gamma=0.5) == pytest.approx(1.0 + 0.5 * (-1 + 1 - 1))
    assert q[0, 1] == 0.0                                      # pure: nothing was stored


def chain(n):
    """A corridor of n states; action 1 moves right, 0 left; reaching the end pays 1 and ends."""
    def step(s, a):
        s2 = max(0, s - 1) if a == 0 else s + 1
        return (1.0, s2, True) if s2 == n else (0.0, s2, False)
    return step


def run_chain(n, episodes, settings, seed, plain=False):
    rng = np.random.default_rng(seed)
    q, model, step = np.zeros((n + 1, 2)), DynaModel(), chain(n)
    for _ in range(episodes):
        s = 0
        for _ in range(200):
            a = choose_action(q[s], 0.3, rng)
            r, s2, done = step(s, a)
            if plain:
                q[s][a] = q_update(q, s, a, r, s2, settings.alpha, settings.gamma, done)
            else:
                dyna_q_step(q, model, s, a, r, s2, done, settings, rng)
            s = s2
            if done:
                break
    return q


def test_q_learning_finds_the_chains_optimal_values():
    q = run_chain(4, 300, LearningSettings(planning_steps=0), seed=1)
    # Q*(s, right) = gamma^(steps to the end - 1)
    assert q[:4, 1] == pytest.approx([0.8 ** 3, 0.8 ** 2, 0.8, 1.0], abs=1e-3)


def test_dyna_with_no_planning_is_plain_q_learning_bit_for_bit():
    s = LearningSettings(planning_steps=0)
    a, b = run_chain(6, 30, s, seed=7), run_chain(6, 30, s, seed=7, plain=True)
    assert a.tobytes() == b.tobytes()
    assert run_chain(6, 30, LearningSettings(planning_steps=5), seed=7).tobytes() != a.tobytes()


def test_dyna_planning_learns_faster():
    optimum = 0.8 ** 7
    errors = {n: np.mean([abs(run_chain(8, 6, LearningSettings(planning_steps=n), seed)[0, 1] - optimum)
                          for seed in range(5)]) for n in (0, 20)}
    assert errors[20] < 0.5 * errors[0]


def test_dyna_plans_only_from_what_it_saw():
    model, q, rng = DynaModel(), np.zeros((3, 2)), np.random.default_rng(0)
    assert model.plan(q, 5, 0.5, 0.8, rng) == [] and not q.any()
    model.learn(0, 1, 1.0, 1, False)
    touched = model.plan(q, 4, 0.5, 0.8, rng)
    assert touched == [(0, 1)] * 4
    assert q[0, 1] == pytest.approx(1 - 0.5 ** 4) and q.sum() == q[0, 1]


def test_dyna_q_step_by_hand_updates_then_remembers_then_plans():
    q, model, rng = np.zeros((3, 2)), DynaModel(), np.random.default_rng(0)
    settings = LearningSettings(alpha=0.5, planning_steps=3)
    touched = dyna_q_step(q, model, 0, 1, 1.0, 1, True, settings, rng)
    assert touched == [(0, 1)] * 3                               # planning replays the step just seen
    assert q[0, 1] == pytest.approx(1 - 0.5 ** 4) and q.sum() == q[0, 1]   # 1 real + 3 planned updates
    assert len(model) == 1
    q2 = np.zeros((3, 2))
    assert dyna_q_step(q2, DynaModel(), 0, 1, 1.0, 1, True, LearningSettings(alpha=0.5, planning_steps=0), rng) == []
    assert q2[0, 1] == 0.5                                       # no planning: one Q update


def test_smdp_update_discounts_by_gamma_to_the_k():
    q = np.zeros((2, 3))
    q[1] = [10.0, 0.0, 4.0]
    expected = 0.5 * (1 + 0.8 * 2 + 0.8 ** 2 * 3 + 0.8 ** 3 * 10)
    assert smdp_update(q, 0, 2, [1.0, 2.0, 3.0], 1, alpha=0.5, gamma=0.8) == pytest.approx(expected)
    assert smdp_update(q, 0, 2, [1.0, 2.0, 3.0], 1, 0.5, 0.8, terminal=True) == pytest.approx(
        0.5 * (1 + 1.6 + 1.92))
    assert smdp_update(q, 0, 1, [2.0], 1, 0.45, 0.8) == q_update(q, 0, 1, 2.0, 1, 0.45, 0.8)
    with pytest.raises(navmem.NavmemError, match="at least one step"):
        smdp_update(q, 0, 1, [], 1, 0.5, 0.8)


def test_smdp_update_on_a_scripted_k_step_behaviour():
    """A behaviour that always takes k steps with reward 1 each, then the episode ends."""
    q = np.zeros((1, 1))
    for _ in range(200):
        q[0, 0] = smdp_update(q, 0, 0, [1.0] * 4, 0, alpha=0.3, gamma=0.9)
    # Fixed point: Q = (1 + .9 + .81 + .729) + .9^4 Q
    assert q[0, 0] == pytest.approx(3.439 / (1 - 0.9 ** 4), rel=1e-6)


def test_greedy_ties_are_broken_at_random_and_only_among_the_best():
    rng = np.random.default_rng(0)
    picks = [greedy_action([0.0, 0.0, 0.0, -1.0], rng) for _ in range(3000)]
    counts = np.bincount(picks, minlength=4)
    assert counts[3] == 0 and counts[:3].min() > 900
    assert greedy_action([0.0, 2.0, 1.0], rng) == 1


def test_exploration_schedule():
    assert exploration_rate(0, 1000.0) == 1.0
    assert exploration_rate(1000, 1000.0) == pytest.approx(math.exp(-1))
    rng = np.random.default_rng(3)
    assert all(choose_action([0.0, 5.0], 0.0, rng) == 1 for _ in range(100))
    assert {choose_action([0.0, 5.0], 1.0, rng) for _ in range(100)} == {0, 1}


@pytest.mark.parametrize("kwargs, words", [
    ({"alpha": 0.0}, "LearningSettings.alpha = 0.0 is out of range: it must be a number in (0, 1]"),
    ({"alpha": 1.5}, "LearningSettings.alpha = 1.5 is out of range"),
    ({"gamma": -0.1}, "LearningSettings.gamma = -0.1 is out of range"),
    ({"planning_steps": -1}, "LearningSettings.planning_steps = -1 is out of range"),
])
def test_learning_settings_out_of_range(kwargs, words):
    with pytest.raises(navmem.NavmemError) as info:
        LearningSettings(**kwargs)
    assert words in str(info.value)


@pytest.mark.parametrize("degrees, arcs, class_of_turned_angle", [
    (0.0, 8, 0), (44.999, 8, 0), (45.0, 8, 1), (359.999, 8, 7), (360.0, 8, 0), (-0.001, 8, 7),
    (-45.0, 8, 7), (-45.001, 8, 6), (-90.0, 4, 3), (720.0 + 100.0, 4, 1), (123.0, 1, 0),
])
def test_turned_angle_bin_edges(degrees, arcs, class_of_turned_angle):
    assert turned_angle_class(math.radians(degrees), arcs) == class_of_turned_angle


def test_turned_angle_memory_sums_the_rotations_and_resets():
    world = navmem.World("paper", pose=(4.5, 4.5, 0.0))
    memory = TurnedAngle(arcs=4)
    for _ in range(13):                         # 13 spins of 6.9 degrees: 89.4 degrees left
        memory.update(world.step("spin_left").rotation)
    assert math.degrees(memory.angle) == pytest.approx(13 * math.degrees(0.12))
    assert memory.class_of_turned_angle == 0
    memory.update(world.step("spin_left").rotation)
    assert memory.class_of_turned_angle == 1                    # past 90 degrees
    memory.reset()
    assert memory.angle == 0.0 and memory.class_of_turned_angle == 0
    with pytest.raises(navmem.NavmemError, match="TurnedAngle.arcs = 0 is out of range"):
        TurnedAngle(arcs=0)


# -- step sizes by visit count, the random phase, prioritised sweeping (issue 13) ----------------


def test_inverse_exploration_schedule_by_hand():
    assert exploration_rate(0, 100.0, "inverse") == 1.0
    assert exploration_rate(300, 100.0, "inverse") == pytest.approx(0.25)
    assert exploration_rate(300, 100.0) == pytest.approx(math.exp(-3))


def test_nonzero_fraction_counts_the_cells_of_visited_states():
    q, visits = np.zeros((3, 1, 1, 4)), np.zeros((3, 1, 1, 4), dtype=np.int64)
    assert navmem.nonzero_fraction(q, visits) == 0.0
    visits[0, 0, 0, 1] = visits[2, 0, 0, 3] = 1                    # states 0 and 2 seen: 8 reachable cells
    q[0, 0, 0, 1], q[2, 0, 0, 0], q[1, 0, 0, 0] = 0.3, -1.0, 5.0   # state 1 unseen: its cell does not count
    assert navmem.nonzero_fraction(q, visits) == pytest.approx(2 / 8)


A, B = (0, 0, 0), (1, 0, 0)



def test_the_random_phase_acts_at_random_until_enough_cells_are_non_zero():
    b = navmem.behaviour_registry()["curve_turn_right"]
    learner = navmem.BehaviourLearner("paper", b, learning=LearningSettings(random_phase=0.99, planning_steps=0),
                                      seed=1)
    assert learner._epsilon(1) == 1.0 and learner.phase_end is None
    learner.q[:] = 1.0                                   # every cell non-zero: the phase ends at once
    learner.visits[0, 0, 0, 0] = 1
    assert learner._epsilon(7) == pytest.approx(math.exp(-1 / 1000)) and learner.phase_end == 6   # n from 0 again
    assert learner._epsilon(1006) == pytest.approx(math.exp(-1))


@pytest.mark.parametrize("kwargs, words", [
    (dict(planner="sarsa"), "planner = 'sarsa'"),
    (dict(step_size_power=1.5), "step_size_power = 1.5 is out of range"),
    (dict(random_phase=1.0), "random_phase = 1.0 is out of range"),
    (dict(exploration="cosine"), "exploration = 'cosine'"),
])
def test_new_learning_settings_out_of_range(kwargs, words):
    with pytest.raises(navmem.NavmemError, match=words):
        LearningSettings(**kwargs)
