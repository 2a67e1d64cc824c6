"""Model files, a Processing Image Module's and a behaviour's learned table: damaged, foreign, pickled
or newer files are refused, one clear error each; nothing is ever unpickled; a save is the same bytes
for the same model, and a save killed half-way leaves the previous file whole. The files are the
``models`` fixture's (conftest.py)."""
import pickle
import subprocess
import sys

import numpy as np
import pytest
from helpers import ENV, kill, wait_for

import navmem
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
    again = navmem.save_learner(tmp_path / "again.npz", load(path))
    assert again.read_bytes() == path.read_bytes()          # no time stamps: a hash names a model


CHILD_SAVE = r'''
import sys, time
from pathlib import Path
import navmem
kind, target, signal_file = sys.argv[1:4]
if kind == "learner":
    model = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 150, seed=9)
    save = lambda: navmem.save_learner(target, model)
else:
    model = navmem.train_pim("paper", seed=9, data=navmem.PIMDataSettings(per_region=4, test_per_region=2),
                             region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                             view=navmem.ViewSettings(n_classes=4))
    save = lambda: model.save(target)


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


write_npz = navmem._write_npz
navmem._write_npz = lambda f, arrays: write_npz(Stalling(f), arrays)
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


# -- a save never replaces a file of another kind ---------------------------------------

def test_a_save_refuses_to_overwrite_a_model_of_another_kind_or_a_foreign_file(models, tmp_path):
    pim = navmem.load_pim(models["pim"][0])
    learner = navmem.load_learner(models["learner"][0])
    (tmp_path / "learner.npz").write_bytes(models["learner"][0].read_bytes())
    (tmp_path / "pim.npz").write_bytes(models["pim"][0].read_bytes())
    np.savez(tmp_path / "data.npz", weights=np.arange(3))
    (tmp_path / "notes.txt").write_text("my notes")
    listing = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for save, target, words in [
            (pim.save, "learner.npz", "is a navmem behaviour's learned table file; refusing to write a Processing "
                                      "Image Module over it"),
            (lambda p: navmem.save_learner(p, learner), "pim.npz", "is a navmem Processing Image Module file; "
                                                                   "refusing to write a behaviour's learned table"),
            (pim.save, "data.npz", "is not a navmem model file"),
            (pim.save, "notes.txt", "is not a navmem model file")]:
        with pytest.raises(NavmemError, match=words):
            save(tmp_path / target)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == listing        # nothing touched
    pim.save(tmp_path / "pim.npz")                                                # the same kind: replaced
    navmem.save_learner(tmp_path / "learner.npz", learner)
    (tmp_path / "empty.npz").write_bytes(b"")
    pim.save(tmp_path / "empty.npz")
    navmem.load_pim(tmp_path / "empty.npz")
