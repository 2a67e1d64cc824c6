"""navmem_lab.demos: the demo's trained robot (the bundled one, one trained quickly, a stale file
told apart) and the demo itself."""
import json

import numpy as np
import pytest
from PIL import Image

import navmem
import navmem_lab as lab


@pytest.fixture(scope="module")
def small_robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("robot") / "loop-robot.npz"
    pim, learners = lab.train_robot("loop", iterations=20, seed=1, per_region=10)
    lab.save_robot(path, pim, learners)
    return path, pim, learners


@pytest.mark.parametrize("map_name", ["paper", "maze"])
def test_every_bundled_robot_loads_and_still_fits_the_code(map_name):
    """A change that alters what the image module sees (the raycaster's, say) makes a robot stale; the
    demo would then train a new one in its place, quietly. A bundled robot keeps its whole image module,
    whose Region Classifier learned on its own trajectories (6 x 128 prototypes a class of 100 pixels):
    a few megabytes, not the 20 minutes of training them again at every load."""
    path = lab.bundled_robot(map_name)
    assert path is not None and path.stat().st_size < 6_000_000
    with np.load(path) as npz:
        assert str(npz["format"]) == lab.ROBOT_FORMAT and int(npz["version"]) == lab.ROBOT_VERSION
        meta = json.loads(str(npz["meta"]))
    assert meta["camera"] == {k: v for k, v in navmem.CameraSettings().__dict__.items()}
    pim, learners = lab.load_robot(path, map_name)              # raises if it is stale
    m = navmem.load_map(map_name)                                # on paper every behaviour but turn_back (no dead end)
    assert sorted(learners) == sorted(b.name for b in navmem.BehaviourRegistry.discover() if navmem.scenarios(m, b))
    assert all(lr.iterations >= 10_000 for lr in learners.values())
    assert pim.data.per_region == meta["pim_data"]["per_region"] and lab.bundled_robot("loop") is None


def test_a_saved_robot_comes_back_the_same(small_robot):
    path, pim, learners = small_robot
    pim2, learners2 = lab.load_robot(path, "loop")
    assert sorted(learners2) == sorted(learners)
    for name, lr in learners.items():
        assert learners2[name].q.tobytes() == lr.q.tobytes() and learners2[name].settings == lr.settings
    assert np.array_equal(pim2.view.vq.codebook, pim.view.vq.codebook)


def rewrite(path, out, meta=None, **arrays):
    with np.load(path) as npz:
        parts = {k: npz[k] for k in npz.files}
    m = json.loads(str(parts["meta"]))
    (meta or (lambda m: None))(m)
    parts["meta"] = np.array(json.dumps(m))
    parts.update(arrays)
    np.savez(out, **parts)
    return out


@pytest.mark.parametrize("change, words", [
    (lambda m: m["camera"].update(fov=1.0), "the camera settings changed"),
    (lambda m: m["actions"].update(forward=[0.5, 0.5]), "the actions changed"),
    (lambda m: m["physics"].__setitem__(0, 0.0), "the physics changed"),
    (lambda m: m["behaviours"]["cross_corridor"]["declared"].update(EXIT="left"),
         "behaviour cross_corridor .its declared EXIT = .left., now .straight.. changed"),
    (lambda m: m["behaviours"].pop("curve_go_away"), "the set of behaviours changed"),
])
def test_a_stale_robot_says_what_changed(tmp_path, small_robot, change, words):
    stale = rewrite(small_robot[0], tmp_path / "stale.npz", change)
    with pytest.raises(navmem.NavmemError, match=f"stale.npz: this robot is stale: .*{words}"):
        lab.load_robot(stale, "loop")


def test_a_robot_for_another_map_or_a_renderer_that_changed_is_refused(tmp_path, small_robot):
    with pytest.raises(navmem.NavmemError, match="made for map 'loop-robot'|made for map 'loop', not 'paper'"):
        lab.load_robot(small_robot[0], "paper")
    with np.load(small_robot[0]) as npz:
        seen = npz["render_check"].astype(int)
    for shift, stale in ((1, False), (2, True)):     # a grey level of rounding is no change; two are
        moved = rewrite(small_robot[0], tmp_path / "moved.npz", render_check=np.clip(seen + shift, 0, 255).astype(np.uint8))
        if stale:
            with pytest.raises(navmem.NavmemError, match="this robot is stale: the renderer"):
                lab.load_robot(moved, "loop")
        else:
            assert lab.load_robot(moved, "loop")[0].view.vq.codebook.shape == small_robot[1].view.vq.codebook.shape
    with pytest.raises(navmem.NavmemError, match="behaviour's learned table file, not a trained robot; read it with load_learner"):
        lab.save_learner(tmp_path / "l.npz", small_robot[2]["cross_corridor"])
        lab.load_robot(tmp_path / "l.npz")
    with pytest.raises(navmem.NavmemError, match="trained robot file, not a Processing Image Module; read it with "
                                                 "navmem_lab.load_robot"):
        lab.load_pim(small_robot[0])


def test_the_demo_trains_quickly_when_its_bundled_robot_is_stale(tmp_path, small_robot, monkeypatch):
    stale = rewrite(small_robot[0], tmp_path / "stale.npz", lambda m: m["camera"].update(fov=1.0))
    monkeypatch.setattr(lab.demos, "bundled_robot", lambda name: stale)
    said = []
    info = lab.demo(tmp_path / "out", "loop", iterations=20, per_region=10, max_steps=40,
                       every=5, progress=said.append)
    assert any("the bundled robot does not fit: " in m and "this robot is stale: the camera settings changed since "
               "it was made: training a robot quickly instead" in m for m in said)
    assert any(m.startswith("behaviour 1/") for m in said) and info["robot"].startswith("trained in")
    estimate = [k for k, m in enumerate(said) if m.startswith("estimated time: about ")]
    assert estimate and estimate[0] < min(k for k, m in enumerate(said) if "views" in m)     # before the training
    assert info["steps"] == 40 and info["stopped"] and not info["reached"]
    with Image.open(info["gif"]) as im:
        assert im.n_frames == info["frames"] >= 8 and im.size[0] > 500
    with Image.open(info["png"]) as im:
        assert im.size[0] > 800


def test_the_demo_records_its_activations_and_the_region_estimates(tmp_path, small_robot):
    info = lab.demo(tmp_path / "out", "loop", robot=small_robot[0], start="1", target="3", max_steps=400,
                       progress=None)
    assert info["robot"] == "loaded from loop-robot.npz" and (info["start"], info["target"]) == ("1", "3")
    assert info["regions"][0] == "1" and 0.0 <= info["region_right"] <= 1.0
    for name, _, _, outcome in info["activations"]:
        assert name in small_robot[2] and outcome in ("right_region", "wrong_region", "released", "timeout", "contact")
    assert info["reached"] == (info["regions"][-1] == "3")


def test_demo_refuses_a_task_to_where_it_starts(tmp_path):
    with pytest.raises(navmem.NavmemError, match="the start and the target are both region 2"):
        lab.demo(tmp_path / "out", "loop", start="2", target="2")
    assert not (tmp_path / "out").exists()


def test_demo_on_a_map_of_two_separate_loops(tmp_path):
    (tmp_path / "two.txt").write_text("F7F7\nLJLJ\n", encoding="utf-8")
    info = lab.demo(tmp_path / "out", str(tmp_path / "two.txt"), iterations=20, max_steps=30, progress=False)
    assert len(info["regions"]) >= 1 and info["gif"].exists() and info["robot"].startswith("trained")


# -- a robot file the user named is that robot, or an error: never silently another one ----

@pytest.mark.parametrize("make, words", [
    (lambda d, models, robot: d / "missing.npz", "missing.npz: no such file"),
    (lambda d, models, robot: models["pim"][0], "is a navmem Processing Image Module file, not a trained robot"),
    (lambda d, models, robot: rewrite(robot, d / "stale.npz", lambda m: m["camera"].update(fov=1.0)),
     "stale.npz: this robot is stale: the camera settings changed"),
])
def test_a_named_robot_that_cannot_be_used_is_an_error_not_another_robot(tmp_path, models, small_robot, make, words):
    said = []
    with pytest.raises(navmem.NavmemError, match=words):
        lab.demo(tmp_path / "out", "loop", robot=make(tmp_path, models, small_robot[0]), iterations=20,
                 per_region=10, max_steps=40, progress=said.append)
    assert not any(m.startswith("behaviour 1/") for m in said)             # nothing was trained instead
    assert not (tmp_path / "out" / "demo.gif").exists()


def test_save_robot_refuses_to_overwrite_a_file_of_another_kind_before_any_work(tmp_path, models, small_robot):
    pim_copy = tmp_path / "pim.npz"
    pim_copy.write_bytes(models["pim"][0].read_bytes())
    before = pim_copy.read_bytes()
    said = []
    with pytest.raises(navmem.NavmemError, match="pim.npz: is a navmem Processing Image Module file; refusing to "
                                                 "write a trained robot over it"):
        lab.demo(tmp_path / "out", "loop", train=True, iterations=20, per_region=10, max_steps=40,
                 save_to=pim_copy, progress=said.append)
    assert pim_copy.read_bytes() == before and not said                   # refused before the training
    with pytest.raises(navmem.NavmemError, match="refusing to write a trained robot"):
        lab.save_robot(pim_copy, small_robot[1], small_robot[2])
    assert pim_copy.read_bytes() == before
    again = tmp_path / "robot.npz"                                         # a robot over a robot is fine
    again.write_bytes(small_robot[0].read_bytes())
    lab.save_robot(again, small_robot[1], small_robot[2])
    with pytest.raises(navmem.NavmemError, match="not both"):
        lab.demo(tmp_path / "out", "loop", train=True, robot=small_robot[0])


def test_a_view_classifier_trained_again_fits_within_floating_point_drift_not_beyond(small_robot):
    path, pim, _ = small_robot
    vq = pim.view.vq
    saved = (vq.codebook.copy(), vq.mean.copy(), vq.scale.copy())
    assert lab.model_files._same_view_classes(vq, *saved)
    drift = (saved[0] * (1 + 3e-6), saved[1], saved[2])         # another machine's last bits
    assert lab.model_files._same_view_classes(vq, *drift)
    moved = (saved[0] + 0.01 * np.abs(saved[0]).max(), saved[1], saved[2])
    assert not lab.model_files._same_view_classes(vq, *moved)
    swapped = (saved[0][::-1].copy(), saved[1], saved[2])      # the same units, other classes
    assert not lab.model_files._same_view_classes(vq, *swapped, rtol=100.0)
    assert not lab.model_files._same_view_classes(vq, saved[0][:-1], saved[1], saved[2])
    pim2, _ = lab.load_robot(path, "loop")                      # the saved View Classifier, to the bit
    with np.load(path) as npz:
        assert pim2.view.vq.codebook.tobytes() == npz["view_codebook"].tobytes()
        assert pim2.view.vq.scale.tobytes() == npz["view_scale"].tobytes()
