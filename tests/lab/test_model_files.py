"""Model files, a Processing Image Module's and a behaviour's learned table: damaged, foreign, pickled
or newer files are refused, one clear error each; nothing is ever unpickled; a save is the same bytes
for the same model, and a save killed half-way leaves the previous file whole. The files are the
``models`` fixture's (conftest.py)."""
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest
from helpers import ENV, kill, wait_for

import navmem
import navmem_lab
from navmem import NavmemError


def members(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def same_members(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def refused(load, path):
    """The one NavmemError load gives for path: on one line, naming the file."""
    with pytest.raises(NavmemError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "\n" not in message, message
    return message


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_truncated_and_flipped_files_are_refused_or_unchanged(models, kind, tmp_path):
    path, load = models[kind]
    data, original = path.read_bytes(), members(path)
    bad = tmp_path / "bad.npz"
    for n in (1, 4, 30, 100, len(data) // 3, len(data) // 2, len(data) - 22, len(data) - 1):
        bad.write_bytes(data[:n])
        assert "cannot be read as an .npz file; it may be truncated or corrupt" in refused(load, bad)
    loaded = 0
    for i in range(0, len(data), max(1, len(data) // 60)):
        damaged = bytearray(data)
        damaged[i] ^= 0xFF
        bad.write_bytes(bytes(damaged))
        try:
            load(bad)
        except NavmemError as err:
            assert str(err).startswith(str(bad)) and "\n" not in str(err)
        else:                    # a flip in a field nobody reads (a time stamp): the same arrays
            assert same_members(members(bad), original)
            loaded += 1
    assert loaded < 30


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_foreign_pickled_newer_and_misnamed_files_are_refused(models, kind, tmp_path):
    path, load = models[kind]
    other = {"learner": "pim", "pim": "learner"}[kind]
    arrays = members(path)

    def variant(name, **changes):
        out = tmp_path / name
        np.savez(out, **{**arrays, **changes})
        return out
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "folder.npz").mkdir()
    (tmp_path / "text.npz").write_text("not a model")
    (tmp_path / "raw.pickle").write_bytes(pickle.dumps({"format": "navmem-pim"}))
    np.savez(tmp_path / "foreign.npz", weights=np.zeros(3), bias=np.ones(2))
    np.savez(tmp_path / "pickled.npz", format=np.array([{"evil": 1}], dtype=object))
    np.savez(tmp_path / "meta_pickled.npz", **{**arrays, "meta": np.array([{"evil": 1}], dtype=object)})
    np.save(tmp_path / "plain.npy", np.zeros(3))
    cases = {
        "empty.npz": "is empty",
        "folder.npz": "is a folder, not a",
        "missing.npz": "no such file",
        "text.npz": "cannot be read as an .npz file",
        "raw.pickle": "cannot be read as an .npz file",
        "foreign.npz": "not a navmem",
        "pickled.npz": "cannot be read as an .npz file",
        "meta_pickled.npz": "cannot be read as an .npz file",
        "plain.npy": "a single .npy array",
        variant("newer.npz", version=np.array(99)).name: "written by a newer navmem (file format version 99)",
        variant("version_text.npz", version=np.array("1")).name: "has no valid integer 'version'",
        variant("version_zero.npz", version=np.array(0)).name: "has no valid integer 'version'",
        variant("tag.npz", format=np.array("navmem-nonsense")).name: "not a navmem",
        variant("no_meta.npz", meta=np.array("{not json")).name: "is inconsistent",
        variant("other_kind.npz", format=np.array(str(members(models[other][0])["format"]))).name:
            "read it with " + {"learner": "load_pim", "pim": "load_learner"}[kind],
    }
    for name, words in cases.items():
        assert words in refused(load, tmp_path / name), name


def test_nothing_is_ever_unpickled(models, tmp_path, monkeypatch):
    def no_pickle(*args, **kwargs):
        raise AssertionError("navmem unpickled something")
    for name in ("load", "loads", "Unpickler"):
        monkeypatch.setattr(pickle, name, no_pickle)
    for path, load in models.values():
        load(path)                                          # whole files load without pickle
    np.savez(tmp_path / "pickled.npz", format=np.array([{"evil": 1}], dtype=object))
    for _, load in models.values():
        with pytest.raises(NavmemError, match="cannot be read"):
            load(tmp_path / "pickled.npz")


def test_saves_are_byte_for_byte_the_same_for_the_same_model(models, tmp_path):
    path, load = models["learner"]
    again = navmem_lab.save_learner(tmp_path / "again.npz", load(path))
    assert again.read_bytes() == path.read_bytes()          # no time stamps: a hash names a model


CHILD_SAVE = r'''
import sys, time
from pathlib import Path
import navmem
import navmem_lab
kind, target, signal_file = sys.argv[1:4]
if kind == "learner":
    model = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 150, seed=9)
    save = lambda: navmem_lab.save_learner(target, model)
else:
    model = navmem_lab.train_pim("paper", seed=9, data=navmem_lab.PIMDataSettings(per_region=4, test_per_region=2),
                                 region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                                 view=navmem.ViewSettings(n_classes=4))
    save = lambda: navmem_lab.save_pim(target, model)


class Stalling:
    """The file being saved: it takes the first 600 bytes, says so, then hangs until killed."""
    def __init__(self, f):
        self.f, self.written = f, 0

    def write(self, data):
        self.written += self.f.write(data)
        if self.written >= 600:
            self.f.flush()
            Path(signal_file).write_text(str(self.written))
            time.sleep(600)
        return len(data)

    def __getattr__(self, name):
        return getattr(self.f, name)


write_npz = navmem_lab.model_files._write_npz
navmem_lab.model_files._write_npz = lambda f, arrays: write_npz(Stalling(f), arrays)
save()
'''


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_a_save_killed_half_way_leaves_the_previous_file_whole(models, kind, tmp_path):
    path, load = models[kind]
    target = tmp_path / "model.npz"
    target.write_bytes(path.read_bytes())
    before = target.read_bytes()
    proc = subprocess.Popen([sys.executable, "-c", CHILD_SAVE, kind, str(target), str(tmp_path / "signal")],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(tmp_path / "signal", proc)
    finally:
        kill(proc)
    assert target.read_bytes() == before                    # the old model, byte for byte
    assert same_members(members(target), members(path))
    load(target)
    partial = [p for p in tmp_path.iterdir() if p.name not in ("model.npz", "signal")]
    assert len(partial) == 1 and partial[0].stat().st_size >= 600     # the half-written temporary file ...
    assert partial[0].name.startswith(".model.npz.tmp") and not partial[0].name.endswith(".npz")  # ... clearly named
    assert sorted(p.name for p in tmp_path.glob("*.npz")) == ["model.npz"]          # and no model
    with pytest.raises(NavmemError):
        load(partial[0])                                    # nor loadable as one
    save = {"learner": navmem_lab.save_learner, "pim": navmem_lab.save_pim}[kind]
    alive = tmp_path / f".model.npz.tmp{os.getppid()}"     # a save going on in a process still running
    alive.write_bytes(b"half")
    save(target, load(target))                              # the next save of that file ...
    assert sorted(p.name for p in tmp_path.iterdir()) == [alive.name, "model.npz", "signal"]   # ... removes it


# -- a save never replaces a file of another kind ---------------------------------------

def test_a_save_refuses_to_overwrite_a_model_of_another_kind_or_a_foreign_file(models, tmp_path):
    pim = navmem_lab.load_pim(models["pim"][0])
    learner = navmem_lab.load_learner(models["learner"][0])
    (tmp_path / "learner.npz").write_bytes(models["learner"][0].read_bytes())
    (tmp_path / "pim.npz").write_bytes(models["pim"][0].read_bytes())
    np.savez(tmp_path / "data.npz", weights=np.arange(3))
    (tmp_path / "notes.txt").write_text("my notes")
    listing = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for save, target, words in [
            (lambda p: navmem_lab.save_pim(p, pim), "learner.npz", "is a navmem behaviour's learned table file; refusing to write a Processing "
                                      "Image Module over it"),
            (lambda p: navmem_lab.save_learner(p, learner), "pim.npz", "is a navmem Processing Image Module file; "
                                                                   "refusing to write a behaviour's learned table"),
            (lambda p: navmem_lab.save_pim(p, pim), "data.npz", "is not a navmem model file"),
            (lambda p: navmem_lab.save_pim(p, pim), "notes.txt", "is not a navmem model file")]:
        with pytest.raises(NavmemError, match=words):
            save(tmp_path / target)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == listing        # nothing touched
    navmem_lab.save_pim(tmp_path / "pim.npz", pim)                                                # the same kind: replaced
    navmem_lab.save_learner(tmp_path / "learner.npz", learner)
    (tmp_path / "empty.npz").write_bytes(b"")
    navmem_lab.save_pim(tmp_path / "empty.npz", pim)
    navmem_lab.load_pim(tmp_path / "empty.npz")


# -- The Processing Image Module's file ------------------------------------------


@pytest.fixture(scope="module")
def saved(pim, tmp_path_factory):
    path = tmp_path_factory.mktemp("pim") / "pim.npz"
    return navmem_lab.save_pim(path, pim)


def test_save_and_load_give_the_same_module(pim, saved):
    back = navmem_lab.load_pim(saved)
    with np.load(saved, allow_pickle=False) as f:
        assert str(f["format"]) == "navmem-pim" and int(f["version"]) == navmem_lab.PIM_VERSION
    world = navmem.World("paper", seed=5)
    views = [pim.cameras.render(world.random_pose()) for _ in range(5)]
    left, right = np.stack([v.left for v in views]), np.stack([v.right for v in views])
    for a, b in zip(pim.classify(left, right), back.classify(left, right)):
        np.testing.assert_array_equal(a, b)
    assert back.seed == 3 and back.map.labels == pim.map.labels and back.data == pim.data
    assert back.map.text() == pim.map.text() and [r.palette for r in back.map.regions] == \
        [r.palette for r in pim.map.regions]                      # the map travels inside the file
    assert back.region.settings == pim.region.settings and back.view.settings == pim.view.settings


def test_a_truncated_file_is_refused_by_name(saved, tmp_path):
    bad = tmp_path / "cut.npz"
    bad.write_bytes(saved.read_bytes()[:len(saved.read_bytes()) // 2])
    with pytest.raises(navmem.NavmemError, match=r"cut\.npz: .*truncated or corrupt"):
        navmem_lab.load_pim(bad)


def test_foreign_files_are_refused_by_name(tmp_path):
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    np.save(tmp_path / "plain.npy", np.zeros(3))
    (tmp_path / "text.npz").write_text("hello")
    np.savez(tmp_path / "pickled.npz", format=np.array([{"a": 1}], dtype=object))
    with pytest.raises(navmem.NavmemError, match=r"other\.npz: not a navmem Processing Image Module.*weights"):
        navmem_lab.load_pim(tmp_path / "other.npz")
    with pytest.raises(navmem.NavmemError, match=r"plain\.npy: a single \.npy array"):
        navmem_lab.load_pim(tmp_path / "plain.npy")
    with pytest.raises(navmem.NavmemError, match=r"text\.npz: cannot be read"):
        navmem_lab.load_pim(tmp_path / "text.npz")
    with pytest.raises(navmem.NavmemError, match=r"pickled\.npz: cannot be read"):
        navmem_lab.load_pim(tmp_path / "pickled.npz")                   # no pickle, ever
    with pytest.raises(navmem.NavmemError, match=r"missing\.npz: no such file"):
        navmem_lab.load_pim(tmp_path / "missing.npz")


def rewrite(saved, path, **changes):
    with np.load(saved, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    arrays.update(changes)
    for k, v in changes.items():
        if v is None:
            del arrays[k]
    np.savez(path, **arrays)
    return path


def test_a_newer_version_or_a_broken_part_is_refused_by_name(saved, tmp_path):
    with pytest.raises(navmem.NavmemError, match=r"new\.npz: written by a newer navmem .*version 3.*upgrade"):
        navmem_lab.load_pim(rewrite(saved, tmp_path / "new.npz", version=np.array(navmem_lab.PIM_VERSION + 1)))
    with pytest.raises(navmem.NavmemError, match=r"part\.npz: .*lacks 'view_codebook'"):
        navmem_lab.load_pim(rewrite(saved, tmp_path / "part.npz", view_codebook=None))
    with pytest.raises(navmem.NavmemError, match=r"shape\.npz: .*inconsistent"):
        navmem_lab.load_pim(rewrite(saved, tmp_path / "shape.npz", layer2_labels=np.zeros((1, 3), np.int64)))


def test_a_failed_save_leaves_the_old_file_intact(pim, saved, tmp_path, monkeypatch):
    path = tmp_path / "keep.npz"
    path.write_bytes(saved.read_bytes())
    before = path.read_bytes()

    def half_then_fail(f, arrays):
        f.write(b"PK\x03\x04 half a file")
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(navmem_lab.model_files, "_write_npz", half_then_fail)
    with pytest.raises(navmem.NavmemError, match="No space left"):
        navmem_lab.save_pim(path, pim)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["keep.npz"]


@pytest.mark.parametrize("version", [1, 2])
def test_a_file_whose_region_classifier_tells_region_labels_is_refused(pim, saved, tmp_path, version):
    """Versions 1 and 2 learned region labels, which alike regions cannot show: train again."""
    rewrite(saved, tmp_path / "old.npz", version=np.array(version))
    with pytest.raises(navmem.NavmemError, match=rf"old.npz: .*version {version}: its Region Classifier tells "
                                                 r"region labels.*train it again"):
        navmem_lab.load_pim(tmp_path / "old.npz")
    assert navmem_lab.load_pim(saved).classes == pim.classes
