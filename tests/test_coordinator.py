"""Activations of behaviours: sides, scenarios, start poses, rewards and the learner's bookkeeping."""
import dataclasses
import math

import numpy as np
import pytest

import navmem
import navmem_lab as lab
from navmem import BehaviourRegistry, BehaviourSettings, GroundTruthPerception, World, behaviour_fits, entry_pose, new_q_table, relative_side, run_activation, scenarios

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


def test_learning_changes_the_table_and_is_reproducible():
    a = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    b = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=3)
    ha, hb = a.learn(300), b.learn(300)
    assert a.q.any() and a.q.tobytes() == b.q.tobytes() and ha == hb
    assert a.iterations >= 300 and sum(x.steps for x in ha) == a.iterations


def test_ground_truth_perception_by_hand():
    world = World(PAPER, pose=(2.7, 4.5, 0.0))                    # corridor 6 facing east: far ahead
    label, view = GroundTruthPerception()(world)
    assert label == "6"
    # Left edge and right edge see the corridor walls (0.5 m across at 30 degrees: 1.0 m, middle),
    # straight ahead is far.
    assert view == 1 * 9 + 2 * 3 + 1


def test_training_interrupted_and_resumed_ends_bit_for_bit_as_one_run(tmp_path):
    b = REGISTRY["cross_corridor"]
    whole = navmem.train_behaviour("loop", b, 1200, seed=4)
    ck = tmp_path / "ck.npz"

    def interrupt(done, goal):                                   # Ctrl-C, somewhere after 500 decisions
        if done > 500:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        navmem.train_behaviour("loop", b, 1200, seed=4, checkpoint=ck, every=200, progress=interrupt)
    assert navmem.load_learner(ck).iterations < whole.iterations
    resumed = navmem.train_behaviour("loop", b, 1200, seed=4, checkpoint=ck, every=200)
    assert resumed.q.tobytes() == whole.q.tobytes()
    assert resumed.history == whole.history and resumed.iterations == whole.iterations
    assert resumed.model.outcomes == whole.model.outcomes


def test_learner_files_refuse_what_is_not_theirs(tmp_path):
    b = REGISTRY["cross_corridor"]
    learner = navmem.train_behaviour("loop", b, 100, seed=1)
    path = navmem.save_learner(tmp_path / "l.npz", learner)
    again = navmem.load_learner(path)
    assert again.q.tobytes() == learner.q.tobytes() and again.history == learner.history
    data = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(navmem.NavmemError, match="cut.npz: cannot be read as an .npz file"):
        navmem.load_learner(tmp_path / "cut.npz")
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    with pytest.raises(navmem.NavmemError, match="other.npz: not a navmem behaviour's learned table"):
        navmem.load_learner(tmp_path / "other.npz")
    with pytest.raises(navmem.NavmemError, match="it was learned with 27 classes of view"):
        class Eight(GroundTruthPerception):
            n_views = 8
        navmem.load_learner(path, Eight())
    with pytest.raises(navmem.NavmemError, match="holds a run with behaviour 'cross_corridor', not 'curve_turn_left'"):
        navmem.train_behaviour("loop", REGISTRY["curve_turn_left"], 200, checkpoint=path)
    with pytest.raises(navmem.NavmemError, match="holds a run with map 'loop', not 'paper'"):
        navmem.train_behaviour("paper", b, 200, checkpoint=path)
    with pytest.raises(navmem.NavmemError, match="holds a run with settings"):
        navmem.train_behaviour("loop", b, 200, checkpoint=path, settings=BehaviourSettings(arcs=1))
    before = path.read_bytes()
    with pytest.raises(navmem.NavmemError):
        navmem.save_learner(tmp_path / "no" / "l.npz", learner)
    assert path.read_bytes() == before


def test_activation_figure(tmp_path):
    b = REGISTRY["cross_corridor"]
    learner = navmem.train_behaviour("loop", b, 300, seed=2)
    lab.plot_activations(learner.history, tmp_path / "fig4.png", "cross corridor", "reward")
    lab.plot_activations(learner.history, tmp_path / "fig5.png", "cross corridor", "contacts")
    assert (tmp_path / "fig4.png").stat().st_size > 5000 and (tmp_path / "fig5.png").stat().st_size > 5000
    with pytest.raises(navmem.NavmemError, match="choose 'reward' or 'contacts'"):
        lab.plot_activations(learner.history, None, what="steps")


@pytest.fixture(scope="module")
def coordinator():
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY}   # untrained tables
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
                else:
                    assert c.q[state][best[0]] == 0.0


def test_choices_are_the_behaviours_that_fit(coordinator):
    five = PAPER.region(5)
    names = {(b.name, exit) for _, b, exit in coordinator.choices(five, "W")}
    assert names == {("four_way_left", "N"), ("four_way_right", "S"), ("four_way_straight", "E")}
    seven = PAPER.region(7)                                     # ├ open N, E, S: its wall is west
    names = {(b.name, exit) for _, b, exit in coordinator.choices(seven, "E")}
    assert names == {("three_way_stem_right", "N"), ("three_way_stem_left", "S")}


def test_one_scripted_activation_is_an_smdp_update_from_belief_to_belief(monkeypatch):
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY}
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
    learners = {b.name: navmem.BehaviourLearner(PAPER, b, seed=0) for b in REGISTRY}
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


def test_reproduce_quick_writes_the_report_and_the_papers_figures(tmp_path):
    info = lab.reproduce(tmp_path / "r", quick=True, seed=0)
    report = info["report"].read_text()
    assert "## Processing Image Module" in report and "region label" in report
    assert report.count("| cross_corridor |") == 1 and "## Navigation tasks" in report
    assert [p.name for p in info["figures"]] == [
        "fig4_cross_corridor_learning_reward.png", "fig5_cross_corridor_learning_contacts.png",
        "fig6_cross_corridor_testing_reward.png", "fig7_cross_corridor_testing_contacts.png",
        "fig8_curve_right_learning_reward.png"]
    assert all(p.stat().st_size > 5000 for p in info["figures"])
    assert len(list((tmp_path / "r" / "tables").glob("*.npz"))) == 15
    with pytest.raises(navmem.NavmemError,
                       match=r"holds a run with other settings \(it differs in seed: \{\"seed\": 0\}\)"):
        lab.reproduce(tmp_path / "r", quick=True, seed=1)
    # In one process, not two: the same figures, bit for bit.
    alone = lab.reproduce(tmp_path / "alone", quick=True, seed=0, workers=1)
    assert alone["behaviours"] == info["behaviours"] and alone["navigation"] == info["navigation"]
    assert alone["report"].read_text().split("\n")[3:] == report.split("\n")[3:]     # all but the timing
    with pytest.raises(navmem.NavmemError, match="workers"):
        lab.reproduce(tmp_path / "w", quick=True, workers=0)


def test_learned_after_counts_activations_to_a_run_of_successes():
    def acts(outcomes):
        return [navmem.Activation("b", "1", "N", "S", 1, 0.0, 0, o) for o in outcomes]
    ok, bad = "right_region", "timeout"
    assert lab.learned_after(acts([bad, ok, ok, bad, ok, ok, ok]), run=3) == 7
    assert lab.learned_after(acts([ok, ok]), run=3) is None
    assert lab.learned_after(acts(["released"] * 5)) == 5


def test_ablations_give_one_row_per_behaviour_and_variant():
    rows = lab.ablation("memory", seeds=2, iterations=200, behaviours=["curve_turn_left"], tests=3)
    assert [(r[0], r[1]) for r in rows] == [("curve_turn_left", "memory (8 arcs)"),
                                           ("curve_turn_left", "no memory (1 arc)")]
    assert all(len(r[4]) == 2 and 0 <= r[2] <= 1 for r in rows)
    rows = lab.ablation("dyna", seeds=1, iterations=200, behaviours=["cross_corridor"])
    assert [r[1] for r in rows] == ["Dyna (5 planning steps)", "plain Q-learning"]
    with pytest.raises(navmem.NavmemError, match="unknown ablation 'luck'; the ablations are memory, dyna"):
        lab.ablation("luck")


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
