"""Looking inside the learners: Q-table heatmaps, Dyna update traces, reprs and notebook images."""
import inspect
import io
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import navmem
import navmem_lab as lab
from navmem import DynaModel, LearningSettings, Update, dyna_q_step, q_update

ROOT = Path(navmem.__file__).resolve().parent
REGISTRY = navmem.BehaviourRegistry.discover()


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def png_size(data: bytes) -> tuple:
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "PNG"
        return im.size


@pytest.fixture(scope="module")
def learner():
    learner = navmem.BehaviourLearner("loop", REGISTRY["curve_turn_right"], seed=3)
    learner.learn(150)
    return learner


# -- the trace of every update ---------------------------------------------------

def test_a_dyna_step_records_one_real_and_planning_steps_planning_updates():
    rng = np.random.default_rng(0)
    q, model, trace = np.zeros((5, 2)), DynaModel(keep=3), []
    settings = LearningSettings(planning_steps=4)
    for k in range(20):
        s, a = k % 4, k % 2
        dyna_q_step(q, model, s, a, float(k % 3 == 0), s + 1, s == 3, settings, rng, trace)
    kinds = [u.kind for u in trace]
    assert len(trace) == 20 * 5 and kinds == ["real", "planning", "planning", "planning", "planning"] * 20
    steps = lab.dyna_steps(trace)
    assert len(steps) == 20 and all(len(p) == 4 for _, p in steps)
    replay = np.zeros((5, 2))                 # the trace holds every change: replayed, it makes the table
    for u in trace:
        assert replay[u.state][u.action] == pytest.approx(u.old)
        replay[u.state][u.action] = u.new
    assert replay.tobytes() == q.tobytes()


def test_the_real_update_in_the_trace_is_q_update_and_a_function_can_record():
    q = np.array([[0.0, 1.0], [2.0, 0.5]])
    seen = []
    dyna_q_step(q.copy(), DynaModel(), 0, 1, 1.0, 1, False, LearningSettings(planning_steps=0),
                np.random.default_rng(0), seen.append)
    assert seen == [Update("real", 0, 1, 1.0, q_update(q, 0, 1, 1.0, 1, 0.45, 0.8))]


def test_a_learner_traces_exactly_planning_steps_updates_per_decision(learner):
    trace = []
    before = learner.iterations
    learner.learn(60, trace=trace)
    decisions = learner.iterations - before
    steps = lab.dyna_steps(trace)
    assert len(steps) == decisions
    assert all(len(p) == learner.learning.planning_steps for _, p in steps)
    assert {u.state for u in trace} <= set(np.ndindex(learner.q.shape[:3]))


def test_dyna_steps_refuses_a_trace_that_starts_with_planning():
    with pytest.raises(navmem.NavmemError, match="must begin with a real update"):
        lab.dyna_steps([Update("planning", (0, 0, 0), 1, 0.0, 1.0)])


def test_plot_trace_marks_one_dyna_step(tmp_path, learner):
    trace = []
    learner.learn(20, trace=trace)
    fig = lab.plot_trace(trace, step=0, inputs=learner.behaviour.inputs)
    counts = fig.axes[0].images[0].get_array()
    assert counts.shape == (len({u.state for u in trace}), len(navmem.ACTIONS)) and counts.sum() == len(trace)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == [str(k) for k in range(1, learner.learning.planning_steps + 1)]
    assert lab.plot_trace(trace, tmp_path / "t.png") == tmp_path / "t.png"
    assert png_size((tmp_path / "t.png").read_bytes())[0] > 600
    with pytest.raises(navmem.NavmemError, match="out of range"):
        lab.plot_trace(trace, step=10_000)
    with pytest.raises(navmem.NavmemError, match="the trace is empty"):
        lab.plot_trace([])


# -- Q-tables as heatmaps ----------------------------------------------------------

def test_q_table_heatmap_rows_are_the_visited_states(learner):
    fig = lab.plot_q_tables(learner)
    shown = fig.axes[0].images[0].get_array()
    visited = [s for s in np.ndindex(learner.q.shape[:3]) if np.any(learner.q[s] != 0)]
    assert shown.shape == (len(visited), len(navmem.ACTIONS))
    assert np.array_equal(np.asarray(shown), np.array([learner.q[s] for s in visited]))
    every = lab.plot_q_tables(learner, states="all").axes[0].images[0].get_array()
    assert every.shape == (int(np.prod(learner.q.shape[:3])), len(navmem.ACTIONS))
    ticks = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert ticks[0] == lab.state_label(visited[0], learner.behaviour.inputs) and ticks[0].startswith("c")
    with pytest.raises(navmem.NavmemError, match="'visited', 'all'"):
        lab.plot_q_tables(learner, states="some")


def test_state_labels_name_only_the_inputs_used():
    assert lab.state_label((3, 1, 7), navmem.SIGHT_AND_MEMORY) == "v3 c6 t7"
    assert lab.state_label((0, 0, 2), navmem.BLIND) == "c5 t2"
    assert lab.state_label((4, 5, 0), navmem.SIGHT) == "v4 c10"


def test_q_tables_from_files_and_a_folder(tmp_path, learner):
    other = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=1)
    other.learn(40)
    (tmp_path / "tables").mkdir()
    navmem.save_learner(tmp_path / "tables" / "a.npz", learner)
    navmem.save_learner(tmp_path / "tables" / "b.npz", other)
    fig = lab.plot_q_tables(tmp_path / "tables")
    titles = [ax.get_title() for ax in fig.axes if ax.images]
    assert titles[0].startswith("curve turn right") and titles[1].startswith("cross corridor")
    assert lab.plot_q_tables({"x": learner, "y": other}, tmp_path / "q.png").is_file()
    (tmp_path / "empty").mkdir()
    with pytest.raises(navmem.NavmemError, match="empty: a folder with no learner files"):
        lab.plot_q_tables(tmp_path / "empty")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(navmem.NavmemError, match="bad.npz: cannot be read"):
        lab.plot_q_tables([tmp_path / "bad.npz"])


# -- the command line ------------------------------------------------------------------

@pytest.fixture(scope="module")
def pim_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("show") / "pim.npz"
    navmem.train_pim("loop", seed=0, data=navmem.PIMDataSettings(per_region=12)).save(path)
    return path


def test_show_writes_every_picture(tmp_path, learner, pim_file):
    navmem.save_learner(tmp_path / "right.npz", learner)
    for args, name in ((("qtables", str(tmp_path / "right.npz")), "q.png"),
                       (("codebooks", str(pim_file)), "cb.png"),
                       (("views", str(pim_file)), "v.png"),
                       (("trace", "curve_turn_left", "--map", "loop", "--iterations", "40"), "t.png")):
        out = run("show", *args, "-o", str(tmp_path / name))
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip().endswith(f"wrote {(tmp_path / name).resolve()}")
        assert png_size((tmp_path / name).read_bytes())[0] > 300
    assert "real and" in out.stdout and "planning updates of curve_turn_left's table" in out.stdout


@pytest.mark.parametrize("args, words", [
    (("show", "qtables", "nothing.npz"), "nothing.npz: no such file"),
    (("show", "trace", "fly_away"), "no behaviour 'fly_away'"),
    (("show", "codebooks", "pim.npz", "-o", "cb.jpg"), "the output must be a .png file"),
    (("show", "views", "pim.npz", "-o", "no/where/v.png"), "the folder no/where does not exist"),
    (("aliasing", "--map", "atlantis"), "no map 'atlantis'"),
    (("aliasing", "--arcs", "0"), "aliasing.arcs = 0 is out of range"),
    (("demo", "--robot", "robot.txt"), "a robot file must end in .npz"),
])
def test_show_and_aliasing_errors_are_one_line(tmp_path, args, words):
    out = run(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert words in out.stderr and "Traceback" not in out.stderr
    assert not list(tmp_path.iterdir())


# -- what the REPL and a notebook show ---------------------------------------------------

def test_every_public_class_has_its_own_repr():
    for name in navmem.__all__:
        obj = getattr(navmem, name)
        if inspect.isclass(obj):
            assert obj.__repr__ is not object.__repr__, name


def test_reprs_say_what_you_hold(learner):
    world = navmem.World("loop", seed=0)
    hits = navmem.cast_rays(world.map.grid, 0.2, 1.3, 0.9, np.ones(3), np.zeros(3))
    assert repr(hits).startswith("RayHits(3 rays, distance ")
    assert repr(learner).startswith("BehaviourLearner('curve_turn_right', ") and "table (1, 6, 8, 6)" in repr(learner)
    assert repr(REGISTRY) == "BehaviourRegistry(15 behaviours)"
    assert repr(navmem.TurnedAngle(8)) == "TurnedAngle(0.0 deg, class 0 of 8 arcs)"
    assert "alpha=0.45" in repr(LearningSettings()) and "arcs=8" in repr(navmem.BehaviourSettings())
    assert repr(Update("real", (0, 0, 1), 2, 0.0, 0.5)) == \
        "Update(kind='real', state=(0, 0, 1), action=2, old=0.0, new=0.5)"


def test_notebook_images(learner, pim_file):
    world = navmem.World("loop", pose=(0.9, 2.7, math.pi / 2))
    for obj in (world.map, world, world.see(), learner, navmem.load_pim(pim_file)):
        width, height = png_size(obj._repr_png_())
        assert width >= 100 and height >= 100, type(obj).__name__


def test_a_learner_file_shows_the_table_it_acts_by(tmp_path):
    learner = navmem.train_behaviour("loop", REGISTRY["curve_turn_left"], 60, seed=2, every=20, keep_best=2)
    assert learner.kept is not None
    learner.q = learner.q + 1.0                   # the learning table, now unlike the kept one
    navmem.save_learner(tmp_path / "l.npz", learner)
    shown = lab.plot_q_tables(tmp_path / "l.npz", states="all").axes[0].images[0].get_array()
    assert np.array_equal(np.asarray(shown), learner.kept["q"].reshape(-1, len(navmem.ACTIONS)))
