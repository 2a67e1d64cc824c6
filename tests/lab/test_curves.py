"""navmem_lab.curves: the intervals and the area against hand-computed values, the curve table and the
effects on rows made up for the purpose, a tiny learning sweep resumed, and `navmem curves`."""
import dataclasses
import json
import math

import pytest

import navmem
import navmem_lab as lab
from navmem_lab.cli import main

SPEC = lab.SweepSpec("grid", {"planning_steps": (0, 20)}, behaviours=("curve_turn_right",), seeds=4,
                     budgets=(250, 500, 1000), tests=10)


def test_area_under_the_curve_and_decisions_to_by_hand():
    assert lab.curve_auc((1, 2, 4), (0.0, 1.0, 1.0)) == pytest.approx(0.75)        # equal widths on a log scale
    assert lab.curve_auc((250, 10_000), (0.5, 0.5)) == pytest.approx(0.5)
    assert lab.decisions_to((1, 2, 3, 4), (0.95, 0.5, 0.9, 0.95)) == 3             # 90% for good from 3
    assert lab.decisions_to((1, 2), (0.95, 0.5)) == math.inf


def rows(curves: dict) -> list:
    """Rows of SPEC with these curves: {planning_steps: [curve of seed 0, of seed 1, ...]}."""
    out = []
    for steps, per_seed in curves.items():
        for seed, curve in enumerate(per_seed):
            out.append({"behaviour": "curve_turn_right", "planning_steps": steps, "seed": seed, "activations": 50,
                        "learned_after": 10 + steps, "success": curve[-1], "seconds": 1.0,
                        **{f"success_{b}": r for b, r in zip(SPEC.budgets, curve)}})
    return out


def test_the_curve_table_and_the_effects_on_made_up_rows():
    plain = [(0.2, 0.5, 0.95)] * 4                              # 90% at 1,000 decisions
    dyna = [(0.95, 0.9, 1.0), (0.9, 0.95, 1.0), (0.9, 1.0, 1.0), (1.0, 0.9, 0.9)]     # 90% at 250
    result = lab.SweepResult(SPEC, rows({0: plain, 20: dyna}), 0, 8, False, "here", 1.0)
    table = lab.curve_table(result)
    first, second = table
    assert first["setting"] == {"planning_steps": 0} and first["n"] == 4
    assert first["mean"] == pytest.approx([0.2, 0.5, 0.95]) and first["interval"][0] == (0.2, 0.2)
    assert first["reach"] == 1000 and second["reach"] == 250 and first["learned_after"] == 10
    assert first["auc"] == pytest.approx(((0.2 + 0.5) / 2 + (0.5 + 0.95) / 2) / 2)
    (effect,) = lab.curve_effects(table, {"planning_steps": 0})
    assert effect["ratio"] == 0.25 and effect["halves"] and effect["surely"]        # every resample agrees
    assert effect["d_success"] == pytest.approx([0.7375, 0.4375, 0.025])
    assert effect["d_auc"] > 0 and effect["d_auc_interval"][0] > 0
    text = lab.format_effects([effect])
    assert "| curve_turn_right | planning_steps=20 | planning_steps=0 |" in text and "yes, surely" in text
    never = lab.SweepResult(SPEC, rows({0: [(0.2, 0.5, 0.6)] * 4, 20: dyna}), 0, 8, False, "here", 1.0)
    (effect,) = lab.curve_effects(lab.curve_table(never), {"planning_steps": 0})
    assert effect["ratio"] == 250 / 2000 and effect["baseline_reach"] == math.inf      # censored at 2 x 1,000


def test_a_learning_sweep_writes_its_curve_columns_and_resumes(tmp_path):
    spec = lab.SweepSpec("grid", {"rewards": ("paper",)}, behaviours=("curve_turn_right",), seeds=2,
                         budgets=(60, 120), tests=3, keep=2)
    assert spec.iterations == 120 and spec.reward_set == "varied (see the rewards column)"
    assert spec.columns[-6:] == ("view", "success_60", "success_120", "kept_success", "kept_validation", "kept_at")
    first = lab.sweep(spec, tmp_path / "rows.jsonl", workers=0)
    again = lab.sweep(spec, tmp_path / "rows.jsonl", workers=0)
    assert again.ran == 0 and again.resumed == 2 and again.rows == first.rows
    row = first.rows[0]
    assert row["view"] == "oracle" and row["rewards"] == "paper" and row["success"] == row["success_120"]
    assert 0 <= row["kept_success"] <= 1 and row["kept_at"] >= 60
    with pytest.raises(navmem.NavmemError, match="give increasing numbers of decisions"):
        lab.SweepSpec("grid", {"rewards": ("paper",)}, budgets=(500, 250))
    with pytest.raises(navmem.NavmemError, match="rewards = 'dense' is not one of"):
        lab.SweepSpec("grid", {"rewards": ("dense",)})


def test_navmem_curves_writes_a_report_that_names_the_reward_set(tmp_path, capsys):
    args = ["curves", "random_phase", "-o", str(tmp_path), "--seeds", "2", "--tests", "2", "--budgets", "40,80",
            "--workers", "0", "--quiet"]
    assert main(args) == 0
    report = (tmp_path / "report.md").read_text()
    assert "reward set: varied" in report and "PAPER_REWARDS" in report and "the oracle view" in report
    assert "machine load" in report and "## Effects" in report and (tmp_path / "curves_random_phase.png").stat().st_size
    rows = [json.loads(line) for line in (tmp_path / "random_phase.jsonl").read_text().splitlines()]
    assert len(rows) == 6 and {r["random_phase"] for r in rows} == {0.0, 0.3, 0.6}
    assert main(args) == 0                                    # resumed: nothing is run again
    assert main(["curves", "-o", str(tmp_path / "x"), "--budgets", "10,x"]) == 1
    assert "--budgets 10,x: give whole numbers" in capsys.readouterr().err


def test_the_upper_level_curve_counts_its_blocks(tmp_path):
    learners = {b.name: navmem.BehaviourLearner("loop", b, seed=0) for b in navmem.behaviour_registry()
                if navmem.scenarios(navmem.load_map("loop"), b)}
    curve = lab.upper_level_curve(learners, navmem.GroundTruthPerception(), "scratch", tasks=5, block=2, map="loop",
                                  max_activations=2, region_frames=1)
    assert [b["tasks"] for b in curve["blocks"]] == [2, 4, 5] and curve["region_frames"] == 1
    assert all(0 <= b["interval"][0] <= b["success"] <= b["interval"][1] <= 1 for b in curve["blocks"])
    assert all(1 <= b["activations"] <= 2 and b["shortest"] >= 1 for b in curve["blocks"])
    path = lab.upper_level_report([curve], tmp_path, command="test")
    assert "| scratch | 4 |" in path.read_text() and (tmp_path / "upper.png").stat().st_size
    assert "the oracle view (27 classes of view" in path.read_text() and "after 1 decisions" in path.read_text()
    with pytest.raises(navmem.NavmemError, match="condition = 'luck'"):
        lab.upper_level_curve(learners, navmem.GroundTruthPerception(), "luck", map="loop")


def test_learning_through_the_view_classifier_sees_by_the_pims_classes_of_view(pim, monkeypatch, tmp_path):
    import navmem_lab.sweeps as sweeps_module
    monkeypatch.setitem(sweeps_module._PIMS, "paper", pim)      # the session's small PIM: none trained here
    seen, real = [], navmem.PIMPerception.__call__

    def counting(self, world):
        out = real(self, world)
        seen.append((self.view, out[1]))
        return out
    monkeypatch.setattr(navmem.PIMPerception, "__call__", counting)
    spec = lab.SweepSpec("grid", {"planning_steps": (0,)}, behaviours=("cross_corridor",), seeds=2, budgets=(10, 20),
                         tests=1, view="classifier")
    classifier = lab.sweep(spec, tmp_path / "views-classifier.jsonl", workers=0)
    assert [r["view"] for r in classifier.rows] == ["classifier", "classifier"]
    assert seen and {v for v, _ in seen} == {"cameras"}                 # every look through the cameras
    assert {c for _, c in seen} <= set(range(pim.view.settings.n_classes)) and len({c for _, c in seen}) > 1
    looks = len(seen)
    oracle = lab.sweep(dataclasses.replace(spec, view="oracle"), tmp_path / "views.jsonl", workers=0)
    assert len(seen) == looks and oracle.rows[0]["view"] == "oracle"   # the oracle view never looks through it
    report = lab.learning_report({"views": oracle, "views-classifier": classifier}, tmp_path / "r",
                                 baselines={"views": {"view": "oracle"}, "views-classifier": {"view": "oracle"}})
    text = report.read_text()
    assert "learned and tested through the View Classifier" in text and "learned and tested through the oracle" in text
    assert "| cross_corridor | planning_steps=0, view=classifier | view=oracle |" in text     # paired by seed
    assert (tmp_path / "r" / "curves_views-oracle-and-classifier.png").stat().st_size          # one figure, both
