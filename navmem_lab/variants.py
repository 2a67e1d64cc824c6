"""navmem_lab.variants: the experiment variants, plugged into navmem through its variants seam.

The paper fixes one rule at each of these places; navmem.py holds that rule, and this module
registers others beside it (navmem.register_variant) when the lab is imported, for the
ablations, sweeps and learning curves to compare against the paper's:

    codebook_rule  "olvq1"       OLVQ1 (Kohonen's optimised LVQ1) as RegionSettings.placement
    learning_rate  "inverse_time"  α0·C/(C + t), C = T/100, as train_codebooks' schedule
    planner        "prioritized" prioritised sweeping, as LearningSettings.planner
    step_size      "by_visits"   alpha / n(s, a)^κ, when LearningSettings.step_size_power = κ > 0

and two LVQ rules no code path uses, kept as references beside the paper's LVQ2: LVQ2.1 and
LVQ3 (Kohonen 1990). Each rule is a short pure function with its formula, as in navmem.py;
the batched form of OLVQ1 is checked step for step against olvq1_update (tests/lab/test_variants.py).

Uses from navmem.py: register_variant and check_range (0. Errors and checks), in_window and two_nearest
(4. Processing Image Module), DynaModel, LearningSettings, q_target, Update and trace_recorder
(5. Learning core). in_window is looked up as navmem.in_window when LVQ2.1 runs, so that a course's
own (tests/assignments.py) reaches it too.
"""

from __future__ import annotations

import heapq

import numpy as np

import navmem
from navmem import LearningSettings, Update, check_range, q_target, register_variant, trace_recorder, two_nearest

# -- LVQ: OLVQ1, LVQ2.1, LVQ3 and the inverse-time rate ------------------------


def olvq1_update(m, labels, x, y, rates, alpha_max: float = 0.3) -> tuple:
    """OLVQ1: LVQ1 with a rate per prototype; returns (codebook, rates).

    m_c <- m_c + s·α_c·(x - m_c), then α_c <- min(α_c / (1 + s·α_c), alpha_max).
    A right winner's rate shrinks (like 1/n for a running mean), a wrong one's grows.
    """
    m, rates = np.array(m, dtype=float), np.array(rates, dtype=float)
    c = int(np.argmin(((m - x) ** 2).sum(axis=1)))
    s = 1.0 if labels[c] == y else -1.0
    m[c] += s * rates[c] * (x - m[c])
    rates[c] = min(rates[c] / (1 + s * rates[c]), alpha_max)
    return m, rates


def lvq21_update(m, labels, x, y, alpha: float, window: float = 0.3) -> np.ndarray:
    """LVQ2.1: the two nearest i, j differ in class, one of them is right (r, the other w),
    x is in the window: m_r <- m_r + α·(x - m_r), m_w <- m_w - α·(x - m_w). Else nothing moves."""
    m = np.array(m, dtype=float)
    i, j, d = two_nearest(m, x)
    if (labels[i] == y) != (labels[j] == y) and navmem.in_window(d[i], d[j], window):
        r, w = (i, j) if labels[i] == y else (j, i)
        m[r] += alpha * (x - m[r])
        m[w] -= alpha * (x - m[w])
    return m


def lvq3_update(m, labels, x, y, alpha: float, window: float = 0.3, epsilon: float = 0.1) -> np.ndarray:
    """LVQ3: LVQ2.1, and when both nearest are right, m_k <- m_k + ε·α·(x - m_k) for both
    (ε 0.1 to 0.5), so the prototypes keep following their class, not only its borders."""
    m = np.array(m, dtype=float)
    i, j, _ = two_nearest(m, x)
    if labels[i] == y and labels[j] == y:
        m[[i, j]] += epsilon * alpha * (x - m[[i, j]])
        return m
    return lvq21_update(m, labels, x, y, alpha, window)


def inverse_time_rate(alpha0: float, t: int, C: float) -> float:
    """Inverse-time decay α(t) = α0·C/(C + t): half of α0 after C steps, never zero."""
    return alpha0 * C / (C + t)


def olvq1_steps(m, labels, diff, d2, y, alpha: float, state: dict) -> None:
    """olvq1_update on B codebooks at once, in place (a codebook rule of train_codebooks): every
    prototype's rate starts at train_codebooks' alpha0 and is capped there; ``alpha`` (the schedule's
    rate) is not used.

    Why navmem places its codebooks by LVQ1 at a falling rate, not by this: OLVQ1's rate GROWS after
    a wrong answer. Where classes overlap so much that most winners are wrong (one colour plane of a
    10x10 view), most steps push a prototype away from the data at the capped rate, and the codebook
    flees and grows without bound (docs/guide/pim.rst, "How the defaults were chosen"); LVQ1's rate
    cannot grow and sums to α0·T/2. fit_lvq_networks refuses a codebook that has left the data.
    """
    b, alpha0 = state["b"], state["alpha0"]
    if "rates" not in state:                           # the first step: every rate starts at alpha0
        state["rates"] = np.full(labels.shape, alpha0)
    rates = state["rates"]
    c = np.argmin(d2, axis=1)
    s = np.where(labels[b, c] == y, 1.0, -1.0)
    a = rates[b, c]
    m[b, c] += (s * a)[:, None] * diff[b, c]
    rates[b, c] = np.minimum(a / (1 + s * a), alpha0)


def inverse_time_schedule(alpha0: float, t: int, T: int) -> float:
    """The inverse-time rate as a schedule of train_codebooks: C = T/100 (LVQ_PAK's habit), so that
    α has fallen about a hundredfold by the end."""
    return inverse_time_rate(alpha0, t, T / 100)


# -- Q-learning: the step size by visit count and prioritised sweeping ---------


def visit_step_size(alpha0: float, n: int, kappa: float) -> float:
    """The step size of the n-th update of a (state, action) pair: alpha0 / n^kappa.

    kappa = 0 is the fixed alpha0; kappa = 1 makes Q(s, a) the running mean of its targets;
    kappa in (0.5, 1] satisfies the Robbins-Monro conditions (sum alpha = inf, sum alpha^2 < inf),
    so that the values settle even where aliasing makes the targets noisy. n < 1 counts as 1.
    """
    return alpha0 / max(n, 1) ** kappa


def expected_target(q, outcomes, gamma: float, value=None) -> float:
    """The model's expected target of a pair: the mean over its remembered outcomes (R, S', terminal)
    of q_target, R + gamma * max_a Q(S', a) (R alone at a terminal one). ``value(s)``, if given,
    is max_a Q(s, a) (a cache of it)."""
    if value is None:
        return sum(q_target(q, r, s2, gamma, end) for r, s2, end in outcomes) / len(outcomes)
    return sum(r if end else r + gamma * value(s2) for r, s2, end in outcomes) / len(outcomes)


def sweep_priority(q, s, a: int, outcomes, gamma: float, value=None) -> float:
    """Prioritised sweeping's priority of (s, a): how far its value is from the model's target,

        P(s, a) = | E[R + gamma * max_a' Q(S', a')] - Q(s, a) |

    the expectation over the outcomes the model remembers of (s, a) (expected_target).
    """
    return abs(expected_target(q, outcomes, gamma, value) - float(q[s][a]))


class PrioritizedSweeping(navmem.DynaModel):
    """Prioritised sweeping (Moore and Atkeson 1993; Sutton and Barto, section 8.4): the model of
    DynaModel, and which pairs lead to each state, so that planning works back from a change.

    After a real step of (s, a) the queue gets (s, a) and every predecessor (s̄, ā) of s (a pair a
    remembered outcome of which leads to s), each with its sweep_priority if that exceeds θ. Each
    planning update pops the pair of highest priority, moves it to its expected target,

        Q(s, a) <- Q(s, a) + alpha * (E[R + gamma * max_a' Q(S', a')] - Q(s, a)),

    and queues the predecessors of s with their new priorities. The queue starts empty at every
    real step (so that a learner saved and resumed goes on bit for bit), and planning ends early
    when it runs dry: with a sparse reward most steps change nothing worth propagating.
    """

    def __init__(self, keep: int = 1, threshold: float = 1e-3):
        super().__init__(keep)
        check_range("PrioritizedSweeping", "threshold", threshold, 0.0, 1e6)
        self.threshold = threshold
        self.predecessors = {}      # s' -> {(s, a): remembered outcomes of (s, a) that lead to s'}

    def learn(self, s, a: int, reward: float, s_next, terminal: bool) -> None:
        """Model(S, A) <- (R, S', terminal), and S' remembers (S, A) as a predecessor while that outcome is kept."""
        seen = self.outcomes.get((s, a), [])
        if len(seen) == self.keep:                      # the oldest outcome is forgotten
            _, gone, gone_end = seen[0]
            if not gone_end:
                links = self.predecessors[gone]
                links[(s, a)] -= 1
                if not links[(s, a)]:
                    del links[(s, a)]
        super().learn(s, a, reward, s_next, terminal)
        if not terminal:
            links = self.predecessors.setdefault(s_next, {})
            links[(s, a)] = links.get((s, a), 0) + 1

    def plan(self, q, n: int, alpha: float, gamma: float, rng: np.random.Generator, trace=None) -> list:
        """Up to n prioritised updates of ``q`` (in place) after the real step learned last (self.last);
        returns the cells touched. ``rng`` is not used: the order is the priorities' (ties by cell)."""
        if self.last is None or n == 0:
            return []
        queue, best, record, touched, values = [], {}, trace_recorder(trace), [], {}

        def value(s0):                                  # max_a Q(s0, a), cached while planning
            v = values.get(s0)
            if v is None:
                v = values[s0] = float(np.max(q[s0]))
            return v

        def push(s0, a0):
            p = sweep_priority(q, s0, a0, self.outcomes[(s0, a0)], gamma, value)
            if p > self.threshold and p > best.get((s0, a0), 0.0):
                best[(s0, a0)] = p
                heapq.heappush(queue, (-p, s0, a0))

        s, a = self.last
        if (s, a) in self.outcomes:
            push(s, a)
        for s0, a0 in sorted(self.predecessors.get(s, ())):
            push(s0, a0)
        while queue and len(touched) < n:
            p, s0, a0 = heapq.heappop(queue)
            if best.get((s0, a0)) != -p:                # a stale entry: the pair was queued again higher
                continue
            del best[(s0, a0)]
            old, was = float(q[s0][a0]), value(s0)
            q[s0][a0] = old + self.step_size(alpha, s0, a0) * (expected_target(q, self.outcomes[(s0, a0)], gamma,
                                                                             value) - old)
            touched.append((s0, a0))
            if record:
                record(Update("planning", s0, a0, old, float(q[s0][a0])))
            values[s0] = float(np.max(q[s0]))
            if values[s0] != was:                       # the predecessors' targets moved: their priorities too
                for s1, a1 in sorted(self.predecessors.get(s0, ())):
                    push(s1, a1)
        return touched

    def __repr__(self):
        return (f"PrioritizedSweeping({len(self)} remembered (state, action) pairs, up to {self.keep} outcomes "
                f"each, θ = {self.threshold:g})")


def prioritized_sweeping(settings: LearningSettings) -> PrioritizedSweeping:
    """The planner "prioritized" of LearningSettings: a PrioritizedSweeping with the settings' model_outcomes
    and priority_threshold."""
    return PrioritizedSweeping(settings.model_outcomes, settings.priority_threshold)


register_variant("codebook_rule", "olvq1", olvq1_steps)
register_variant("learning_rate", "inverse_time", inverse_time_schedule)
register_variant("planner", "prioritized", prioritized_sweeping)
register_variant("step_size", "by_visits", visit_step_size)
