"""The experiment variants of navmem_lab.variants, against hand-computed values and the rules they
replace: OLVQ1 (one sample, and batched in train_codebooks step for step), LVQ2.1, LVQ3, the
inverse-time rate, the step size by visit count and prioritised sweeping; and the seam they plug
into (navmem.VARIANTS, register_variant)."""
import numpy as np
import pytest
from helpers import overlapping_classes, two_codebooks

import navmem
import navmem_lab as lab
from navmem import LearningSettings, dyna_q_step


def close(a, b):
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


M2, L2 = np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([0, 1])
# Three prototypes on a line: 0 (class 0) at 0, 1 (class 1) at 2, 2 (class 1) at 10.
M3, L3 = np.array([[0.0], [2.0], [10.0]]), np.array([0, 1, 1])
A, B = (0, 0, 0), (1, 0, 0)


# -- LVQ -----------------------------------------------------------------------

def test_olvq1_rates():
    m, r = lab.olvq1_update(M2, L2, np.array([1.0, 0.0]), 0, np.array([0.2, 0.3]))
    close(m, [[0.2, 0], [2, 0]])                        # the step uses the old rate
    close(r, [0.2 / 1.2, 0.3])                          # right: the rate shrinks, the loser's stays
    m, r = lab.olvq1_update(M2, L2, np.array([1.0, 0.0]), 1, np.array([0.2, 0.3]))
    close(m, [[-0.2, 0], [2, 0]])
    close(r, [0.25, 0.3])                               # wrong: 0.2/0.8
    _, r = lab.olvq1_update(M2, L2, np.array([1.0, 0.0]), 1, np.array([0.25, 0.1]))
    close(r, [0.3, 0.1])                                # 1/3 capped at 0.3


def test_lvq21_also_moves_when_the_nearest_is_right():
    close(lab.lvq21_update(M3, L3, np.array([1.1]), 1, 0.1), [[-0.11], [1.91], [10.0]])
    close(lab.lvq21_update(M3, L3, np.array([0.9]), 1, 0.1), [[-0.09], [1.89], [10.0]])
    close(lab.lvq21_update(M3, L3, np.array([0.2]), 1, 0.1), M3)       # outside the window
    close(lab.lvq21_update(M3, L3, np.array([6.5]), 0, 0.1), M3)       # neither right


def test_lvq3_pulls_both_when_both_are_right():
    # x = 7 of class 1: nearest 2 (d 3) and 1 (d 5), both right: eps·alpha = 0.01
    close(lab.lvq3_update(M3, L3, np.array([7.0]), 1, 0.1, epsilon=0.1), [[0.0], [2.05], [9.97]])
    # x = 5: nearest 1 (d 3), then a tie at d 5 that goes to the lower index, 0 (wrong): LVQ2.1
    close(lab.lvq3_update(M3, L3, np.array([5.0]), 1, 0.1), [[-0.5], [2.3], [10.0]])
    close(lab.lvq3_update(M3, L3, np.array([1.1]), 1, 0.1),
          lab.lvq21_update(M3, L3, np.array([1.1]), 1, 0.1))          # the border case is LVQ2.1
    close(lab.lvq3_update(M3, L3, np.array([6.5]), 0, 0.1), M3)


def test_lvq21_keeps_still_where_the_next_nearest_is_a_prototype_of_the_same_wrong_class():
    m, labels = np.array([[0.0], [1.0], [3.0]]), np.array([0, 0, 1])
    close(lab.lvq21_update(m, labels, np.array([0.8]), 1, 0.1), m)


def test_the_inverse_time_rate_and_its_schedule():
    assert lab.inverse_time_rate(0.3, 10, 10) == 0.15
    assert lab.inverse_time_schedule(0.3, 10, 1000) == 0.15           # C = T / 100
    assert navmem.variant("learning_rate", "inverse_time", "t") is lab.inverse_time_schedule
    with pytest.raises(navmem.NavmemError, match="schedule = 'cosine' is not one of 'linear', 'inverse_time'"):
        navmem.train_codebooks(np.zeros((1, 2, 1)), np.array([0, 1]), np.zeros((1, 2, 1)), np.array([[0, 1]]),
                               "lvq2", 1, 0.1, np.random.default_rng(0), schedule="cosine")


def test_batched_olvq1_equals_olvq1_update_step_for_step():
    Z, y, m0, labels, steps, train = two_codebooks()
    fast = train("olvq1")
    for b in range(2):
        m, rates = m0[b], np.full(6, 0.1)
        for n in steps:
            m, rates = lab.olvq1_update(m, labels[b], Z[b, n], y[n], rates, alpha_max=0.1)
        np.testing.assert_allclose(fast[b], m, atol=1e-12)


def test_olvq1_placement_diverges_on_overlapping_classes_and_is_refused():
    X, y = overlapping_classes()
    with pytest.raises(navmem.NavmemError, match="diverged"):
        navmem.LVQNetwork.fit(X, y, 2, np.random.default_rng(1),
                              navmem.RegionSettings(placement="olvq1", placement_alpha=0.3))
    with pytest.raises(navmem.NavmemError, match="placement = 'lvq2' is not one of 'lvq1', 'olvq1'"):
        navmem.RegionSettings(placement="lvq2")               # LVQ2 fine-tunes after the placement


# -- Q-learning ----------------------------------------------------------------

def test_visit_step_size_by_hand():
    assert lab.visit_step_size(0.45, 1, 0.8) == 0.45
    assert lab.visit_step_size(0.45, 4, 0.5) == pytest.approx(0.225)
    assert lab.visit_step_size(0.5, 10, 1.0) == pytest.approx(0.05)
    assert lab.visit_step_size(0.45, 7, 0.0) == 0.45             # κ = 0: the paper's fixed alpha
    assert lab.visit_step_size(0.45, 0, 1.0) == 0.45             # not visited yet counts as once


def test_sweep_priority_by_hand():
    q = np.zeros((2, 1, 1, 2))
    q[B] = [0.75, 0.1]
    q[A][0] = 0.1875
    # outcomes of (A, 0): R = 0 into B, and R = 2 ending; expected target ((0 + 0.5 * 0.75) + 2) / 2 = 1.1875
    outcomes = [(0.0, B, False), (2.0, B, True)]
    assert lab.expected_target(q, outcomes, 0.5) == pytest.approx(1.1875)
    assert lab.sweep_priority(q, A, 0, outcomes, 0.5) == pytest.approx(1.0)


def test_prioritized_sweeping_by_hand_works_back_from_the_reward():
    # A --a0, R 0--> B --a1, R 1--> end. alpha = gamma = 0.5, θ = 0.
    settings = LearningSettings(alpha=0.5, gamma=0.5, planning_steps=5, planner="prioritized",
                                priority_threshold=0.0, model_outcomes=1)
    q, model, rng, trace = np.zeros((2, 1, 1, 2)), navmem.new_model(settings), np.random.default_rng(0), []
    assert isinstance(model, lab.PrioritizedSweeping)
    assert dyna_q_step(q, model, A, 0, 0.0, B, False, settings, rng) == []     # nothing is off its target
    touched = dyna_q_step(q, model, B, 1, 1.0, B, True, settings, rng, trace)
    # real: Q(B,1) = 0.5. Queue: (B,1) at |1 - 0.5| = 0.5, its predecessor (A,0) at |0.5 * 0.5 - 0| = 0.25.
    # pop (B,1): 0.5 + 0.5 * (1 - 0.5) = 0.75; V(B) moved, (A,0) requeued at 0.375; pop it: 0.5 * 0.375.
    assert touched == [(B, 1), (A, 0)]
    assert q[B][1] == pytest.approx(0.75) and q[A][0] == pytest.approx(0.1875)
    assert [u.kind for u in trace] == ["real", "planning", "planning"]
    model.learn(A, 0, 0.0, A, False)                     # keep = 1: A's outcome into B is forgotten, and its link
    assert (A, 0) not in model.predecessors[B] and model.predecessors[A] == {(A, 0): 1}


def test_a_learner_with_the_new_options_resumes_bit_for_bit(tmp_path):
    b = navmem.behaviour_registry()["curve_turn_right"]
    learning = LearningSettings(planner="prioritized", planning_steps=3, step_size_power=0.8, exploration="inverse",
                                random_phase=0.2)
    kw = dict(seed=3, every=100, learning=learning, settings=navmem.BehaviourSettings(rewards="paper"))
    lab.train_with_checkpoint("paper", b, 200, checkpoint=tmp_path / "t.npz", **kw)
    resumed = lab.train_with_checkpoint("paper", b, 400, checkpoint=tmp_path / "t.npz", **kw)
    straight = navmem.train_behaviour("paper", b, 400, **kw)
    assert np.array_equal(resumed.q, straight.q) and np.array_equal(resumed.visits, straight.visits)
    assert resumed.phase_end == straight.phase_end is not None and straight.phase_end > 0
    assert straight.visits.sum() == sum(a.steps for a in straight.history)      # one visit a decision


# -- the seam --------------------------------------------------------------------

def test_the_lab_registers_every_variant_beside_the_papers_rules():
    assert {k: sorted(v) for k, v in navmem.VARIANTS.items()} == {
        "codebook_rule": ["lvq1", "lvq2", "olvq1"], "learning_rate": ["inverse_time", "linear"],
        "planner": ["dyna", "prioritized"], "step_size": ["by_visits"]}
    assert isinstance(navmem.new_model(LearningSettings(planner="prioritized")), lab.PrioritizedSweeping)
    assert type(navmem.new_model(LearningSettings())) is navmem.DynaModel


def test_a_registered_rule_is_used_and_a_missing_one_is_named(monkeypatch):
    monkeypatch.setitem(navmem.VARIANTS, "step_size", {})
    with pytest.raises(navmem.NavmemError, match="step_size_power's rule = 'by_visits' is no step_size rule: none"):
        LearningSettings(step_size_power=0.5)
    calls = []
    navmem.register_variant("step_size", "by_visits", lambda a0, n, k: calls.append((a0, n, k)) or 0.25)
    b = navmem.behaviour_registry()["curve_turn_right"]
    learner = navmem.train_behaviour("paper", b, 60, seed=0, every=60,
                                     learning=LearningSettings(step_size_power=0.5, planning_steps=0))
    assert calls[0] == (0.45, 1, 0.5) and len(calls) == learner.visits.sum() >= 60
    fixed = navmem.train_behaviour("paper", b, 60, seed=0, every=60,
                                   learning=LearningSettings(alpha=0.25, planning_steps=0))
    assert learner.q.any() and np.array_equal(learner.q, fixed.q)    # a step of 0.25 each time: alpha = 0.25
    with pytest.raises(navmem.NavmemError, match="planner = 'sarsa' is not one of 'dyna', 'prioritized'"):
        LearningSettings(planner="sarsa")


@pytest.mark.parametrize("args, words", [
    (("policy", "x", abs), "kind = 'policy' is not one of"),
    (("planner", "two words", abs), "is not a word"),
    (("planner", "x", 3), "is int, not a function"),
])
def test_register_variant_refuses_what_is_not_a_rule(args, words):
    with pytest.raises(navmem.NavmemError, match=words):
        navmem.register_variant(*args)
