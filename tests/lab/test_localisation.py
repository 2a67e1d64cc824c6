"""navmem_lab.localisation: the figures of task rows checked by hand (medians of 0, no landmark-free
start, no readings), the table they print, the checks made before any work, and navigation and
localisation tasks with the ground-truth perception on small maps."""
import dataclasses
import math
import warnings

import numpy as np
import pytest

import navmem
import navmem_lab as lab
from navmem_lab.localisation import localisation_inputs

TWIN_LOOPS = "┌┐┌┐\n└┘└┘\n\npalettes:\n* sand\n"      # two alike loops, not joined: every start needs a landmark


PAPER = navmem.load_map("paper")


def row(success=True, activations=2, shortest=2, localised=0, minimum=0, crossings=2, within=True):
    return {"start": "1", "entry": "E", "target": "3", "known": False, "success": success,
            "activations": activations, "shortest": shortest, "localised": localised, "minimum": minimum,
            "crossings": crossings, "within": within}


# -- summarise_tasks, by hand ---------------------------------------------------------

def test_summarise_tasks_by_hand():
    rows = [row(True, 3, 2, 1, 0, 2, True),          # 3 <= 1.5 x 2 + 0: within budget
            row(True, 5, 2, None, 1, 4, False),      # 5 > 1.5 x 2 + 1
            row(False, 4, 2, 3, 1, 4, False),        # 4 <= 1.5 x 2 + 1
            row(True, 2, 1, 2, 2, 1, True)]          # 2 <= 1.5 x 1 + 2
    f = lab.summarise_tasks(rows)
    assert f["tasks"] == 4 and f["success"] == 0.75
    assert f["success_interval"] == pytest.approx((0.3006, 0.9544), abs=1e-4)     # Wilson 3 of 4
    assert f["activations"] == 3.5 and f["shortest"] == 1.75 and f["regions"] == 2.75
    assert f["within_budget"] == 0.75
    assert f["localised_within"] == 0.5
    assert f["localised_interval"] == pytest.approx((0.1500, 0.8500), abs=1e-4)   # Wilson 2 of 4
    assert f["localised_median"] == 2.0 and f["never_localised"] == 1               # median of 1, 3, 2
    assert f["minimum_median"] == 1.0                                               # median of 0, 1, 1, 2


def test_a_median_of_zero_crossings_is_zero_not_missing():
    f = lab.summarise_tasks([row(localised=0, minimum=0), row(localised=0, minimum=0)])
    assert f["localised_median"] == 0.0 and f["minimum_median"] == 0.0
    assert f["never_localised"] == 0


@pytest.mark.filterwarnings("error")                    # np.median([]) would warn and give NaN
def test_when_every_start_needs_a_landmark_the_minimum_median_is_none():
    f = lab.summarise_tasks([row(localised=None, minimum=None, within=False)] * 3)
    assert f["minimum_median"] is None and f["localised_median"] is None
    assert f["never_localised"] == 3 and f["localised_within"] == 0.0
    assert f["within_budget"] == 1.0                      # no minimum counts as 0: 2 <= 1.5 x 2


def test_summarise_tasks_refuses_no_rows():
    with pytest.raises(navmem.NavmemError, match="no tasks to summarise"):
        lab.summarise_tasks([])


# -- the printed table ------------------------------------------------------------

def seed_figures(seed, as_used, rows):
    f = lab.summarise_tasks(rows)
    return {"seed": seed, "class_of_region": 0.9, "baseline": 0.8, "as_used": as_used, "class_of_view": 1.0,
            "seconds": 1.0, "known": f, "unknown": f, "localise": f}


def figures(per_seed, rows):
    f = lab.summarise_tasks(rows)
    return {"m": {"seeds": per_seed, "pooled": {"known": f, "unknown": f, "localise": f}}}


def line(text, start):
    return next(x for x in text.splitlines() if x.startswith(start))


def test_the_table_prints_zero_crossings_as_zero_and_no_readings_as_a_dash():
    rows = [row(localised=0, minimum=0)] * 2
    text = lab.format_localisation_figures(figures([seed_figures(0, None, rows), seed_figures(1, None, rows)], rows))
    assert "nan" not in text
    assert line(text, "| crossings until certain") == ("| crossings until certain: median / the map's own minimum "
                                                        "(median) | 0.0 (0.0-0.0) / 0.0 (0.0-0.0) | 0 / 0 "
                                                        "(0 never certain) |")
    assert line(text, "| class of region as the coordinator") == "| class of region as the coordinator used it | - | |"
    assert line(text, "| class of region right") == ("| class of region right (held-out entry views, noise on) | "
                                                      "90.0 (90.0-90.0)% | |")


def test_the_table_counts_the_seeds_a_figure_is_missing_from():
    good = [row(localised=1, minimum=1)]
    never = [row(localised=None, minimum=None, within=False)]
    text = lab.format_localisation_figures(figures([seed_figures(0, 0.5, good), seed_figures(1, None, never)],
                                                   never))
    assert "nan" not in text
    assert line(text, "| class of region as the coordinator") == ("| class of region as the coordinator used it | "
                                                                  "50.0 (50.0-50.0)%, 1 of 2 seeds | |")
    assert line(text, "| crossings until certain") == ("| crossings until certain: median / the map's own minimum "
                                                        "(median) | 1.0 (1.0-1.0), 1 of 2 seeds / 1.0 (1.0-1.0), "
                                                        "1 of 2 seeds | - / - (1 never certain) |")


# -- the checks before any work --------------------------------------------------------
# The robot (None, {}) cannot be used: a check that came after any work would fail otherwise.

NO_ROBOT = (None, {})


@pytest.mark.parametrize("kw, words", [
    ({"maps": ("loop", "loop")}, "localisation_figures: map 'loop' is given twice"),
    ({"maps": ("loop", navmem.load_map("loop"))}, "map 'loop' is given twice"),
    ({"maps": ("loop", "nosuch")}, "no map 'nosuch'"),
    ({"maps": ()}, "no maps given"),
    ({"tasks": 0}, "localisation_figures.tasks = 0 is out of range"),
    ({"localise": 0}, "localisation_figures.localise = 0 is out of range"),
    ({"seeds": ()}, "no seeds given"),
    ({"seeds": (0, 1, 0)}, "seed 0 is given twice"),
    ({"seeds": (-1,)}, "localisation_figures.seeds = -1 is out of range"),
    ({"seeds": 3}, "must be a list of seeds, e.g. range"),
])
def test_localisation_figures_checks_everything_first(kw, words, monkeypatch):
    monkeypatch.setattr("navmem_lab.localisation.train_pim", lambda *a, **k: pytest.fail("trained before the checks"))
    with pytest.raises(navmem.NavmemError, match=words):
        lab.localisation_figures(NO_ROBOT, **{"maps": ("loop",), **kw})


def test_the_maps_are_loaded_once_whatever_they_are_given_as(tmp_path):
    path = tmp_path / "square.txt"
    path.write_text("┌┐\n└┘\n\npalettes:\n* sand\n", encoding="utf-8")
    maps, seeds = localisation_inputs("f", ["loop", str(path)], iter([2, 0]), 1, 1)
    assert [m.name for m in maps] == ["loop", "square"] and seeds == [2, 0]
    maps, _ = localisation_inputs("f", "tmaze", [0], 1, 1)                     # one map alone, not its letters
    assert [m.name for m in maps] == ["tmaze"]


# -- navigation and localisation tasks, ground truth --------------------------------------

def coordinator(m, seed=0):
    learners = {b.name: navmem.BehaviourLearner(m, b, seed=0) for b in navmem.behaviour_registry()
                if navmem.scenarios(m, b)}                       # untrained tables: the rows, not the skill
    return navmem.Coordinator(m, learners, navmem.GroundTruthPerception(), seed=seed,
                              settings=navmem.CoordinatorSettings(max_activations=4))


def check_rows(m, c, rows, known, far):
    minimum, lower = lab.map_minimum(m), lab.localisation_crossings(m)
    assert len(rows) == len(c.tasks)
    for r, task in zip(rows, c.tasks):
        start = m.region(r["start"])
        hops = m.hops(r["start"])
        assert r["entry"] in start.openings and r["target"] != r["start"] and r["known"] is known
        assert (task.start, task.target, task.known) == (r["start"], r["target"], known)
        assert (r["success"], r["activations"], r["crossings"], r["localised"]) == (
            task.success, task.activations, task.regions, task.localised)
        assert r["shortest"] == hops[r["target"]]
        if far:
            assert r["shortest"] == max(hops.values())
        assert r["minimum"] == (0 if known else minimum[(r["start"], r["entry"])])
        if known:
            assert r["localised"] == 0                   # told where it starts: certain at once
        elif r["localised"] is not None:     # perfect percepts cannot beat a policy that knows the truth
            assert r["localised"] >= lower[(r["start"], r["entry"])]
        assert r["within"] == (r["localised"] is not None and r["minimum"] is not None
                               and r["localised"] <= r["minimum"] + 2)


def test_navigation_tasks_from_known_and_unknown_starts_record_what_the_coordinator_did():
    m = navmem.load_map("loop")
    for known in (True, False):
        c = coordinator(m)
        rows = lab.navigation_tasks(c, known, 4, seed=1)
        check_rows(m, c, rows, known, far=False)
        assert lab.navigation_tasks(coordinator(m), known, 4, seed=1) == rows     # the seed reproduces them


def test_localisation_tasks_go_to_the_farthest_regions():
    for name, told in (("paper", True), ("tmaze", False)):
        m = navmem.load_map(name)
        c = coordinator(m)
        rows = lab.localisation_tasks(c, 4, seed=2)
        check_rows(m, c, rows, False, far=True)
        if told:                                          # paper: every start needs crossings to be told
            assert all(r["minimum"] >= 4 for r in rows)
        else:                                             # tmaze without a compass: no start ever is
            assert all(r["minimum"] is None and not r["within"] for r in rows)


def test_on_twin_loops_no_start_can_be_told_and_the_figures_say_so():
    m = navmem.parse_map(TWIN_LOOPS, name="twins")
    c = coordinator(m)
    rows = lab.localisation_tasks(c, 3, seed=0)
    check_rows(m, c, rows, False, far=True)
    assert all(r["minimum"] is None and r["localised"] is None and not r["within"] for r in rows)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = lab.summarise_tasks(rows)
    assert f["minimum_median"] is None and f["localised_median"] is None and f["never_localised"] == 3
    assert np.isfinite(f["activations"])


# -- the frames on the robot's own trajectories ----------------------------------------

def test_trajectory_frames_are_the_frames_past_a_border_with_their_class():
    m = navmem.load_map("tmaze")
    f = lab.trajectory_frames(coordinator(m), 6, seed=0)
    assert len(f["poses"]) > 0
    assert len(f["poses"]) == len(f["region"]) == len(f["place_class"]) == len(f["crossing"])
    assert (np.diff(f["crossing"]) >= 0).all()
    names = navmem.classes_of_region(m)
    for (x, y, _), r, c in zip(f["poses"], f["region"], f["place_class"]):
        region = m.regions[r]
        assert m.region_at(x, y) is region                                   # the frame is in the region entered
        assert names[c] in {navmem.class_of_region(m, region, side) for side in region.openings}
    again = lab.trajectory_frames(coordinator(m), 6, seed=0)
    assert all(np.array_equal(f[k], again[k]) for k in f)                    # the seed reproduces them
    other = lab.trajectory_frames(coordinator(m), 6, seed=0, split="test")
    assert not np.array_equal(other["poses"][:5], f["poses"][:5])            # a split has its own stream
    with pytest.raises(navmem.NavmemError, match="split 'dev'"):
        lab.trajectory_frames(coordinator(m), 1, split="dev")


@pytest.mark.parametrize("look", navmem.REGION_LOOKS)
def test_trajectory_frames_are_the_looks_the_coordinator_takes(look):
    m = navmem.load_map("paper")
    learners = {b.name: navmem.BehaviourLearner(m, b, seed=0) for b in navmem.behaviour_registry()
                if navmem.scenarios(m, b)}
    c = navmem.Coordinator(m, learners, navmem.GroundTruthPerception(), seed=0,
                           settings=navmem.CoordinatorSettings(max_activations=6, region_look=look))
    f = lab.trajectory_frames(c, 8, seed=0)
    assert isinstance(c.perceive, navmem.GroundTruthPerception)                  # given back as it was
    names = navmem.classes_of_region(m)
    offs = []
    for (_, _, theta), r, k in zip(f["poses"], f["region"], f["place_class"]):
        region = m.regions[r]
        sides = [side for side in region.openings if names[k] == navmem.class_of_region(m, region, side)]
        offs.append(min(abs(navmem.wrap_angle(theta - navmem.SIDE_HEADING[{"N": "S", "S": "N", "E": "W", "W": "E"}[side]]))
                        for side in sides))
    squared = np.array(offs) <= math.radians(3.5)
    if look == "facing_in":                    # one squared-up frame a look, as many as the reads it scored
        assert squared.all() and len(np.unique(f["crossing"])) == len(f["crossing"]) == len(c.reads)
    else:                                      # several frames a crossing, as the behaviour drove them
        assert not squared.all() and len(np.unique(f["crossing"])) < len(f["crossing"])


def test_frame_votes_take_the_last_frames_in_the_region_entered_as_the_coordinator_does():
    frames = {"crossing": np.array([0, 0, 0, 1, 1, 1, 1, 2]), "region": np.array([3, 3, 3, 5, 4, 4, 4, 2]),
              "place_class": np.array([1, 1, 1, 2, 0, 0, 0, 6])}
    read = np.array([1, 2, 2, 2, 0, 3, 3, 6])
    true, voted = lab.frame_votes(frames, read, 4)
    assert true.tolist() == [1, 0, 6]
    assert voted.tolist() == [2, 3, 6]           # crossing 1: region 5's frame is left out (0, 3, 3 -> 3)
    assert lab.frame_votes(frames, read, 2)[1].tolist() == [2, 3, 6]
    read2 = np.array([1, 2, 2, 2, 0, 0, 3, 6])
    assert lab.frame_votes(frames, read2, 2)[1].tolist() == [2, 3, 6]       # 0, 3: a tie goes to the latest
    assert navmem.frame_vote(["a", "b", "b", "a"]) == "a" and navmem.frame_vote(["a", "b", "b"]) == "b"
    with pytest.raises(navmem.NavmemError, match="at least one reading"):
        navmem.frame_vote([])


@pytest.mark.parametrize("kw, words", [({"views": "paths"}, "views = 'paths' is not one of trajectory, entry"),
                                       ({"trajectory_tasks": 2}, "trajectory_tasks = 2 is out of range")])
def test_localisation_figures_checks_its_view_source_first(kw, words, monkeypatch):
    monkeypatch.setattr("navmem_lab.localisation.trajectory_frames", lambda *a, **k: pytest.fail("ran before"))
    with pytest.raises(navmem.NavmemError, match=words):
        lab.localisation_figures(NO_ROBOT, maps=("loop",), **kw)


# -- the upper level's memory, measured ----------------------------------------------

def test_the_upper_level_figures_compare_the_variants_on_the_same_tasks(monkeypatch):
    """navmem upper's figures on the bundled paper robot: every variant meets the same tasks, the shares
    are counts over them, the paired difference is the mean of the per-task differences, and the perfect
    percepts' crossings stand beside the exact yardstick's over the same tasks (some of which succeed).
    A task that has not stopped after 12 activations times out (40 by default): the memoryless level's."""
    for name, settings in lab.UPPER_VARIANTS.items():
        monkeypatch.setitem(lab.UPPER_VARIANTS, name, dataclasses.replace(settings, max_activations=12))
    f = lab.upper_level_figures(lab.load_robot(lab.bundled_robot("paper")), PAPER, seeds=(0,), tasks=3, view="truth")
    rows = f["rows"]
    assert set(rows) == {"belief", "memoryless", "compass", "known", "perfect"}
    keys = [[(r["start"], r["entry"], r["target"]) for r in rows[name]] for name in rows]
    assert all(k == keys[0] for k in keys) and len(keys[0]) == 3
    for name, s in f["summary"].items():
        n = len(rows[name])
        assert s["success"]["count"] == sum(r["success"] for r in rows[name]) and s["success"]["of"] == n
        assert all(r["success"] + r["false_arrival"] + r["timeout"] == 1 for r in rows[name])
        assert all(r["success"] == (r["stopped"] and not r["false_arrival"]) for r in rows[name])
    diff = [r["activations"] - q["activations"] for r, q in zip(rows["belief"], rows["memoryless"])]
    assert f["memory"]["activations"][0] == pytest.approx(sum(diff) / len(diff))
    best = lab.arrival_yardstick(PAPER)["expected"]
    done = [r for r in rows["perfect"] if r["success"]]
    assert done and f["yardstick"]["best"] == pytest.approx(
        sum(best[((r["start"], r["entry"]), r["target"])] for r in done) / len(done))
    text = lab.format_upper_level_figures(f)
    assert "| memoryless, unknown start |" in text and "belief minus memoryless" in text
    assert lab.draw_tasks(PAPER, 3, 0) == [(r["start"], r["entry"], r["target"]) for r in rows["belief"]]


def test_the_belief_step_on_a_big_alike_maze_is_in_proportion_to_its_places():
    m = lab.alike_maze(12, seed=1)
    assert len(m.regions) == 144 and len({r.palette for r in m.regions}) == 1
    assert all(m.hops(m.regions[0].label).get(r.label) is not None for r in m.regions)     # one maze, connected
    r = lab.bench_belief(12, steps=5, dense=False)
    assert r["places"] == len(navmem.places(m)) and r["step_ms"] > 0 and r["dense_build_s"] is None


def test_localisation_shows_progress_in_every_phase():
    """navmem localisation's long phases each show their count as they go: the trajectories the Region
    Classifier learns from (train, val, test), then the navigation and localisation tasks; a small robot
    on the loop map, one task of each kind."""
    robot = lab.train_robot("loop", iterations=200, seed=1, per_region=10)
    said = []
    lab.localisation_figures(robot, maps=("loop",), seeds=(0,), tasks=1, localise=1, trajectory_tasks=3,
                             progress=said.append)
    assert said[0].startswith("estimated time: about ") and "1 map x 1 seed" in said[0]       # before any work
    for split, n in (("train", 3), ("val", 1), ("test", 1)):
        assert [m for m in said if f"seed 0: {split} trajectories: " in m][-1].endswith(f"{n}/{n}"), said
    counts = [m.rsplit(" ", 1)[1] for m in said if "seed 0: navigation and localisation tasks: " in m]
    assert counts == ["1/3", "2/3", "3/3"], said
    assert said[-1].startswith("map loop, seed 0: on held-out trajectories")
