"""What a REPL user meets first: a behaviour's name works wherever a behaviour does, a heading in
degrees is caught, load_learner says what it needs, and a learner learns exactly as long as asked."""
import math

import numpy as np
import pytest

import navmem
from navmem_lab import cli
from navmem_lab.model_files import load_learner, save_learner

REGISTRY = navmem.behaviour_registry()


def test_a_behaviours_name_works_wherever_the_behaviour_does():
    cross = REGISTRY["cross_corridor"]
    by_name = navmem.train_behaviour("paper", "cross_corridor", 100, seed=3)
    by_object = navmem.train_behaviour("paper", cross, 100, seed=3)
    assert by_name.behaviour is cross and np.array_equal(by_name.q, by_object.q)
    paper = navmem.load_map("paper")
    assert navmem.scenarios(paper, "cross_corridor") == navmem.scenarios(paper, cross)
    region, entry, exit = navmem.scenarios(paper, cross)[0]
    assert navmem.behaviour_fits("cross_corridor", region, entry, exit)
    assert navmem.new_q_table("curve_turn_right", 27, 8).shape == navmem.new_q_table(REGISTRY["curve_turn_right"], 27, 8).shape
    assert navmem.behaviour_rewards("cross_corridor", "paper") == navmem.behaviour_rewards(cross, "paper")
    world = navmem.World("paper", seed=0)
    world.reset(navmem.entry_pose(world, region, entry, np.random.default_rng(0)))
    act = navmem.run_activation(world, "cross_corridor", navmem.new_q_table(cross, 27, 8),
                                navmem.GroundTruthPerception(), region, entry, exit, np.random.default_rng(0))
    assert act.behaviour == "cross_corridor"
    assert navmem.BehaviourLearner("paper", "curve_turn_right", seed=0).behaviour.name == "curve_turn_right"


def test_a_misspelt_behaviour_is_refused_with_the_names_there_are():
    with pytest.raises(navmem.NavmemError, match=r"no behaviour 'cross_coridor'; the behaviours are .*cross_corridor"):
        navmem.train_behaviour("paper", "cross_coridor", 100)


@pytest.mark.parametrize("theta", [90.0, -45.0, 180.0, 4 * math.pi + 0.01])
def test_a_heading_far_outside_a_turn_is_refused_with_a_hint_about_degrees(theta):
    with pytest.raises(navmem.NavmemError, match=rf"heading {theta:g} is far outside ±2π: theta is in radians, "
                                                 rf"and {theta:g} degrees is {math.radians(theta):.4f}"):
        navmem.World("paper", pose=(4.5, 4.5, theta))


def test_a_heading_of_a_turn_or_two_is_taken_and_wrapped():
    for theta in (7.0, -4 * math.pi, 12.0):
        assert navmem.World("paper", pose=(4.5, 4.5, theta)).pose.theta == pytest.approx(navmem.wrap_angle(theta))


def test_the_command_line_refuses_a_heading_beyond_a_turn_and_notes_one_that_looks_like_radians(tmp_path, capsys):
    assert cli.main(["render", "--pose", "4.5", "4.5", "400", "-o", str(tmp_path / "v.png")]) != 0
    err = capsys.readouterr().err
    assert err.strip().splitlines() == ["navmem: error: --pose 4.5 4.5 400: THETA is in degrees, -360 to 360"]
    assert cli.main(["render", "--pose", "4.5", "4.5", "1.57", "-o", str(tmp_path / "v.png")]) == 0
    assert "note: --pose THETA is in degrees: 1.57 is 1.57 degrees; 1.57 rad would be 90" in capsys.readouterr().err
    assert cli.main(["render", "--pose", "4.5", "4.5", "90", "-o", str(tmp_path / "w.png")]) == 0
    assert "note" not in capsys.readouterr().err


class _TwelveViews(navmem.GroundTruthPerception):
    """A perception with 12 classes of view, as an image module's View Classifier might have."""

    ground_truth = False
    n_views = 12

    def __call__(self, world):
        label, view = super().__call__(world)
        return label, view % 12


def test_load_learner_says_which_perception_a_table_needs(tmp_path):
    learner = navmem.train_behaviour("paper", "cross_corridor", 60, perceive=_TwelveViews(), seed=0)
    path = save_learner(tmp_path / "cross.npz", learner)
    with pytest.raises(navmem.NavmemError, match=r"learned with 12 classes of view, an image module's View "
                                                 r"Classifier: give the perception it learned through, "
                                                 r"perceive=PIMPerception\(load_pim\(FILE\)\).*; none was given "
                                                 r"\(the ground truth's has 27\)"):
        load_learner(path)
    assert load_learner(path, _TwelveViews()).iterations == learner.iterations
    truth = save_learner(tmp_path / "truth.npz", navmem.train_behaviour("paper", "cross_corridor", 60, seed=0))
    with pytest.raises(navmem.NavmemError, match=r"learned with 27 classes of view, the ground-truth view "
                                                 r"\(GroundTruthPerception\): give no perceive; the perception "
                                                 r"given has 12"):
        load_learner(truth, _TwelveViews())


def test_a_learners_count_is_every_decision_and_stopping_changes_nothing():
    """learner.iterations counts every decision exactly, at most one activation past the goal (an
    activation is never cut), so that learning to 300 and on to 500 is the run that learns to 500; the
    learner says how many were asked for beside how many it made (500 asked, 511 made here)."""
    learner = navmem.train_behaviour("paper", "cross_corridor", 500, seed=0)
    assert learner.iterations == sum(a.steps for a in learner.history)
    assert 500 < learner.iterations < 500 + learner.behaviour.timeout and learner.asked == 500
    assert f"{learner.iterations} iterations (500 asked: an activation is never cut)" in repr(learner)
    part = navmem.train_behaviour("paper", "cross_corridor", 300, seed=0)
    before = part.iterations
    part.learn(500 - part.iterations)
    assert np.array_equal(part.q, learner.q) and part.history == learner.history and part.asked == 500 > before
    fresh = navmem.BehaviourLearner("paper", "cross_corridor")
    assert fresh.asked == 0 and "asked" not in repr(fresh)
