"""navmem_lab.experiments: reproduce (the report and the paper's figures; a run killed and run again;
a damaged stamp), the ablations, and the image module's evaluation against its 1-NN baseline."""
import subprocess
import sys

import numpy as np
import pytest
from helpers import ENV, kill

import navmem
import navmem_lab as lab
from navmem import NavmemError

REGISTRY = navmem.BehaviourRegistry.discover()
PAPER = navmem.load_map("paper")


# -- reproduce --------------------------------------------------------------------

def test_reproduce_quick_writes_the_report_and_the_papers_figures(tmp_path):
    info = lab.reproduce(tmp_path / "r", quick=True, seed=0)
    report = info["report"].read_text()
    assert "## Image module, per map" in report and "class of region" in report
    image, navigation = report.split("## Behaviours")[0], report.split("## Navigation tasks")[1]
    assert image.index("| paper |") < image.index("| paper-painted |")           # the alike map first
    assert navigation.index("| paper | known |") < navigation.index("| paper | unknown |") \
        < navigation.index("| paper-painted | known |") < navigation.index("| paper-painted | unknown |")
    assert report.count("| cross_corridor |") == 1 and "[Wilson 95%]" in report
    assert report.split("\n")[3] == lab.QUICK_NOTE and "only check that the pipeline runs" in lab.QUICK_NOTE
    assert "Reward set DEFAULT_REWARDS" in report and "| final table | kept table |" in report
    assert "| region changes per task | shortest route |" in report
    assert "## Memory ablation" in report and report.count("| curve_turn_left | ") == 2     # behaviours and memory
    assert {(r["behaviour"], r["setting"]["arcs"]) for r in info["memory"]} == {
        (b, a) for b in ("curve_turn_right", "curve_turn_left") for a in (8, 1)}
    assert all(0 <= r["low"] <= r["mean"] <= r["high"] <= 1 for r in info["memory"])
    assert [p.name for p in info["figures"]] == [
        "fig4_cross_corridor_learning_reward.png", "fig5_cross_corridor_learning_contacts.png",
        "fig6_cross_corridor_testing_reward.png", "fig7_cross_corridor_testing_contacts.png",
        "fig8_curve_right_learning_reward.png"]
    assert all(p.stat().st_size > 5000 for p in info["figures"])
    assert len(list((tmp_path / "r" / "tables").glob("*.npz"))) == 15
    with pytest.raises(navmem.NavmemError,
                       match=r"holds a run with other settings \(it differs in seed: \{\"seed\": 0\}\)"):
        lab.reproduce(tmp_path / "r", quick=True, seed=1)
    # The tables the two worker processes learned are those one learns alone, to the bit.
    see = navmem.PIMPerception(lab.load_pim(tmp_path / "r" / "pim.npz"), region="truth", view="truth")
    for name in ("cross_corridor", "three_way_wall_right_straight"):
        alone = navmem.train_behaviour("paper", REGISTRY[name], 400, see, seed=0, keep_best=2)   # as --quick
        assert lab.save_learner(tmp_path / "alone.npz", alone).read_bytes() == (tmp_path / "r" / "tables" /
                                                                                 f"{name}.npz").read_bytes()
    # Run again into the same folder, in one process, not two: it keeps the image modules, the tables
    # and the memory ablation's rows, says so, and gives the same figures, bit for bit.
    said = []
    again = lab.reproduce(tmp_path / "r", quick=True, seed=0, workers=1, progress=said.append)
    assert again["behaviours"] == info["behaviours"] and again["navigation"] == info["navigation"]
    assert again["report"].read_text().split("\n")[3:] == report.split("\n")[3:]     # all but the timing
    assert any("image module of map paper: reusing" in m for m in said)
    assert any("image module of map paper-painted: reusing" in m for m in said)
    assert not any("training views" in m for m in said) and any("resuming from 8 runs found in" in m for m in said), said
    with pytest.raises(navmem.NavmemError, match="workers"):
        lab.reproduce(tmp_path / "w", quick=True, workers=0)


def reproduce_until(out, words):
    """Run `navmem reproduce --quick` and kill it as soon as its progress says ``words``."""
    proc = subprocess.Popen([sys.executable, "-m", "navmem_lab", "reproduce", "--quick", "--workers", "1", "-o", str(out)],
                            env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:
            if words in line:
                break
        else:
            raise AssertionError(f"reproduce ended without saying {words!r}")
    finally:
        kill(proc)


def test_navmem_reproduce_killed_and_run_again_learns_the_same_tables(tmp_path):
    out, last = tmp_path / "run", sorted(n for n, b in REGISTRY.behaviours.items() if navmem.scenarios(PAPER, b))[-1]
    reproduce_until(out, "curve_turn_left:")                # killed after three behaviours
    tables = out / "tables"
    before = {p.name: p.read_bytes() for p in tables.glob("*.npz")}
    assert {"cross_corridor.npz", "curve_go_away.npz", "curve_turn_left.npz"} <= set(before) and len(before) < 15
    reproduce_until(out, f"{last}:")                         # run again, killed after the fifteenth
    after = {p.name: p.read_bytes() for p in tables.glob("*.npz")}
    assert len(after) == 15 and all(after[name] == data for name, data in before.items())  # not learned again
    see = navmem.PIMPerception(lab.load_pim(out / "pim.npz"), region="truth", view="truth")
    for name in ("curve_turn_left", "four_way_go_away", last):       # learned before the first kill, and after it
        alone = navmem.train_behaviour("paper", REGISTRY[name], 400, see, seed=0, keep_best=2)   # as --quick
        assert lab.save_learner(tmp_path / "alone.npz", alone).read_bytes() == after[f"{name}.npz"], name


def test_a_damaged_run_stamp_or_checkpoint_says_what_to_do(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_bytes(b"\xff\x00{")
    with pytest.raises(NavmemError, match="run.json is not a navmem run stamp .*write into a new folder"):
        lab.reproduce(run, quick=True)
    (run / "run.json").unlink()
    (run / "run.json").mkdir()
    with pytest.raises(NavmemError, match="run.json is not a navmem run stamp"):
        lab.reproduce(run, quick=True)
    (tmp_path / "afile").write_text("")
    with pytest.raises(NavmemError, match="afile is a file: reproduce writes into a folder"):
        lab.reproduce(tmp_path / "afile", quick=True)
    ck = tmp_path / "ck.npz"
    ck.write_bytes(b"PK\x03\x04 damaged")
    with pytest.raises(NavmemError, match=r"ck\.npz: cannot be read .*delete the checkpoint to learn from the start"):
        lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 100, checkpoint=ck)
    with pytest.raises(NavmemError, match="cannot write the checkpoint .*does not exist"):
        lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 100, checkpoint=tmp_path / "no" / "ck.npz")


# -- ablations --------------------------------------------------------------------

def test_ablations_give_one_row_per_behaviour_and_variant():
    rows = lab.ablation("memory", seeds=2, iterations=200, behaviours=["curve_turn_left"], tests=3)
    assert [(r[0], r[1]) for r in rows] == [("curve_turn_left", "memory (8 arcs)"),
                                           ("curve_turn_left", "no memory (1 arc)")]
    assert all(len(r[4]) == 2 and 0 <= r[2] <= 1 for r in rows)
    rows = lab.ablation("dyna", seeds=1, iterations=200, behaviours=["cross_corridor"])
    assert [r[1] for r in rows] == ["Dyna (5 planning steps)", "plain Q-learning"]
    with pytest.raises(navmem.NavmemError, match="unknown ablation 'luck'; the ablations are memory, dyna"):
        lab.ablation("luck")


# -- the image module's evaluation (the ``pim`` fixture: conftest.py) -------------

def test_evaluate_reports_both_and_refuses_the_training_seed(pim):
    r = lab.evaluate_pim(pim)
    assert r["seed"] == 4 and r["n"] == 40 * 4 and r["n_views"] == 18 * 4      # 40 places, 18 regions, 4 each
    assert r["classes"] == navmem.classes_of_region(pim.map) and len(r["classes"]) == 7
    for key in ("class_of_region", "baseline", "class_of_view"):
        assert 1 / 7 < r[key] <= 1, key
    assert r["confusion"].shape == (7, 7) and r["confusion"].sum() == 160
    assert np.trace(r["confusion"]) == round(160 * r["class_of_region"])
    rows = r["confusion"].sum(axis=1)
    assert r["by_class"]["four-way"] == pytest.approx(r["confusion"][3, 3] / rows[3])
    assert rows[r["classes"].index("corridor")] == 20 * 4          # a class counts as often as its places
    with pytest.raises(navmem.NavmemError, match="other than the training seed 3"):
        lab.evaluate_pim(pim, seed=3)


def test_nearest_neighbour_baseline_finds_itself():
    rng = np.random.default_rng(0)
    images = rng.integers(0, 255, (20, 2, 10, 10, 3)).astype(np.uint8)
    labels = rng.integers(0, 5, 20)
    np.testing.assert_array_equal(lab.nearest_neighbour_regions(images, labels, images[::-1]), labels[::-1])
