"""A behaviour learning alone, kept in a file: keep_best's kept table, train_with_checkpoint's resumed runs
(after Ctrl-C, or a process killed between checkpoints) bit for bit as one run, and learner files that
refuse what is not theirs (navmem_lab.model_files)."""
import math
import subprocess
import sys

import numpy as np
import pytest
from helpers import ENV, kill, wait_for

import navmem
import navmem_lab
from navmem import BehaviourRegistry, BehaviourSettings, GroundTruthPerception, NavmemError

REGISTRY = BehaviourRegistry.discover()


def test_keep_best_keeps_the_best_validated_table_and_leaves_learning_as_it_was(tmp_path):
    b = REGISTRY["four_way_left"]
    plain = navmem.train_behaviour("paper", b, 900, seed=2, every=300)
    ck = tmp_path / "kept.npz"
    kept = navmem_lab.train_with_checkpoint("paper", b, 900, seed=2, every=300, keep_best=6, checkpoint=ck)
    live = navmem_lab.load_learner(ck)
    np.testing.assert_array_equal(live.live_q, plain.q)         # validation does not disturb learning
    np.testing.assert_array_equal(live.q, kept.q)               # a loaded learner acts by the kept table
    assert live.history == plain.history
    # The kept table is one of the three checkpoints' and scores what its validation said.
    scores, ends = [], []
    for n in (300, 600, 900):
        at = navmem.train_behaviour("paper", b, n, seed=2, every=300)
        ends.append(at.iterations)                                  # an activation runs to its end
        scores.append(at.success_rate(6, seed=[2, 17, at.iterations]))
        if at.iterations == kept.kept["iterations"]:
            np.testing.assert_array_equal(kept.q, at.q)
    assert kept.kept["score"] == max(scores)
    assert kept.kept["iterations"] == ends[max(i for i, v in enumerate(scores) if v == max(scores))]
    np.testing.assert_array_equal(kept.q, kept.kept["q"])
    again = navmem_lab.load_learner(ck)
    assert again.kept["score"] == kept.kept["score"] and again.kept["iterations"] == kept.kept["iterations"]
    np.testing.assert_array_equal(again.kept["q"], kept.q)
    resumed = navmem_lab.train_with_checkpoint("paper", b, 900, seed=2, every=300, keep_best=6, checkpoint=ck)
    np.testing.assert_array_equal(resumed.q, kept.q)               # a finished run resumes to the same rules


def test_a_learner_acting_by_its_kept_table_learns_on_from_its_live_one(tmp_path):
    b = REGISTRY["four_way_left"]
    whole = navmem.train_behaviour("paper", b, 900, seed=1, every=300, keep_best=4)
    part = navmem.train_behaviour("paper", b, 600, seed=1, every=300, keep_best=4)
    navmem_lab.save_learner(tmp_path / "part.npz", part)            # saved while acting by its kept table
    resumed = navmem_lab.train_with_checkpoint("paper", b, 900, seed=1, every=300, keep_best=4, checkpoint=tmp_path / "part.npz")
    np.testing.assert_array_equal(resumed.live_q, whole.live_q)
    np.testing.assert_array_equal(resumed.q, whole.q)
    assert resumed.history == whole.history and resumed.kept["iterations"] == whole.kept["iterations"]
    with pytest.raises(navmem.NavmemError, match="keep_best"):
        navmem_lab.train_with_checkpoint("paper", b, 1200, seed=1, every=300, keep_best=0, checkpoint=tmp_path / "part.npz")


def test_training_interrupted_and_resumed_ends_bit_for_bit_as_one_run(tmp_path):
    b = REGISTRY["cross_corridor"]
    whole = navmem.train_behaviour("loop", b, 1200, seed=4)
    ck = tmp_path / "ck.npz"

    def interrupt(done, goal):                                   # Ctrl-C, somewhere after 500 decisions
        if done > 500:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        navmem_lab.train_with_checkpoint("loop", b, 1200, seed=4, checkpoint=ck, every=200, progress=interrupt)
    assert navmem_lab.load_learner(ck).iterations < whole.iterations
    resumed = navmem_lab.train_with_checkpoint("loop", b, 1200, seed=4, checkpoint=ck, every=200)
    assert resumed.q.tobytes() == whole.q.tobytes()
    assert resumed.history == whole.history and resumed.iterations == whole.iterations
    assert resumed.model.outcomes == whole.model.outcomes


def test_learner_files_refuse_what_is_not_theirs(tmp_path):
    b = REGISTRY["cross_corridor"]
    learner = navmem.train_behaviour("loop", b, 100, seed=1)
    path = navmem_lab.save_learner(tmp_path / "l.npz", learner)
    again = navmem_lab.load_learner(path)
    assert again.q.tobytes() == learner.q.tobytes() and again.history == learner.history
    data = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(navmem.NavmemError, match="cut.npz: cannot be read as an .npz file"):
        navmem_lab.load_learner(tmp_path / "cut.npz")
    np.savez(tmp_path / "other.npz", weights=np.zeros(3))
    with pytest.raises(navmem.NavmemError, match="other.npz: not a navmem behaviour's learned table"):
        navmem_lab.load_learner(tmp_path / "other.npz")
    with pytest.raises(navmem.NavmemError, match="it was learned with 27 classes of view"):
        class Eight(GroundTruthPerception):
            n_views = 8
        navmem_lab.load_learner(path, Eight())
    with pytest.raises(navmem.NavmemError, match="holds a run with behaviour 'cross_corridor', not 'curve_turn_left'"):
        navmem_lab.train_with_checkpoint("loop", REGISTRY["curve_turn_left"], 200, checkpoint=path)
    with pytest.raises(navmem.NavmemError, match="holds a run with map 'loop', not 'paper'"):
        navmem_lab.train_with_checkpoint("paper", b, 200, checkpoint=path)
    with pytest.raises(navmem.NavmemError, match="holds a run with settings"):
        navmem_lab.train_with_checkpoint("loop", b, 200, checkpoint=path, settings=BehaviourSettings(arcs=1))
    before = path.read_bytes()
    with pytest.raises(navmem.NavmemError):
        navmem_lab.save_learner(tmp_path / "no" / "l.npz", learner)
    assert path.read_bytes() == before


def same_learners(a, b):
    assert a.q.tobytes() == b.q.tobytes()
    assert a.model.outcomes == b.model.outcomes and list(a.model.outcomes) == list(b.model.outcomes)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert a.history == b.history and a.iterations == b.iterations


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    """cross_corridor on the loop map, 900 decisions, seed 4, never interrupted, and its file."""
    learner = navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=4)
    return learner, navmem_lab.save_learner(tmp_path_factory.mktemp("whole") / "whole.npz", learner)


def test_ctrl_c_again_and_again_then_resumed_is_the_uninterrupted_run(whole_run, tmp_path):
    whole, whole_file = whole_run
    ck = tmp_path / "ck.npz"
    stops = iter([150, 330, 520, 700])
    at = [next(stops)]                          # the next stop, changed by interrupt

    def interrupt(done, goal):
        if done > at[0]:
            at[0] = next(stops, math.inf)
            raise KeyboardInterrupt
    for _ in range(4):
        with pytest.raises(KeyboardInterrupt):
            navmem_lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100,
                                   progress=interrupt)
        assert navmem_lab.load_learner(ck).iterations < whole.iterations
    resumed = navmem_lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100)
    same_learners(resumed, whole)
    assert ck.read_bytes() == whole_file.read_bytes()      # the checkpoint is the uninterrupted run's file
    with pytest.raises(NavmemError, match="holds a run with seed 4, not 5"):
        navmem_lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 900, seed=5, checkpoint=ck)


CHILD_TRAIN = r'''
import sys, time
from pathlib import Path
import navmem
import navmem_lab
checkpoint, signal_file = sys.argv[1:3]

def progress(done, goal):
    if done > 450:                        # between the checkpoints at 400 and 500 decisions
        Path(signal_file + ".part").write_text(str(done))
        Path(signal_file + ".part").replace(signal_file)
        time.sleep(600)
navmem_lab.train_with_checkpoint("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 900, seed=4,
                       checkpoint=checkpoint, every=100, progress=progress)
'''


def test_a_training_process_killed_between_checkpoints_resumes_bit_for_bit(whole_run, tmp_path):
    whole, whole_file = whole_run
    ck = tmp_path / "ck.npz"
    proc = subprocess.Popen([sys.executable, "-c", CHILD_TRAIN, str(ck), str(tmp_path / "signal")], env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(tmp_path / "signal", proc)
    finally:
        kill(proc)
    assert 100 <= navmem_lab.load_learner(ck).iterations < 450 < int((tmp_path / "signal").read_text())
    resumed = navmem_lab.train_with_checkpoint("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100)
    same_learners(resumed, whole)
    assert ck.read_bytes() == whole_file.read_bytes()
