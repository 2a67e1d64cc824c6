"""navmem_lab.plots: activations (the paper's Figures 4-8), Q-tables as heatmaps, the Dyna updates of
one step, the image module's three pictures, and ``navmem show``, which draws them. The ``learner``,
``pim`` and ``pim_file`` fixtures are in conftest.py."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import png_size

import navmem
import navmem_lab as lab

ROOT = Path(navmem.__file__).resolve().parent
REGISTRY = navmem.BehaviourRegistry.discover()


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem_lab", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


# -- activations ------------------------------------------------------------------

def test_activation_figure(tmp_path):
    b = REGISTRY["cross_corridor"]
    learner = navmem.train_behaviour("loop", b, 300, seed=2)
    lab.plot_activations(learner.history, tmp_path / "fig4.png", "cross corridor", "reward")
    lab.plot_activations(learner.history, tmp_path / "fig5.png", "cross corridor", "contacts")
    assert (tmp_path / "fig4.png").stat().st_size > 5000 and (tmp_path / "fig5.png").stat().st_size > 5000
    with pytest.raises(navmem.NavmemError, match="choose 'reward' or 'contacts'"):
        lab.plot_activations(learner.history, None, what="steps")


# -- the trace of every update ----------------------------------------------------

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


# -- Q-tables as heatmaps ---------------------------------------------------------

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
    lab.save_learner(tmp_path / "tables" / "a.npz", learner)
    lab.save_learner(tmp_path / "tables" / "b.npz", other)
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


def test_a_learner_file_shows_the_table_it_acts_by(tmp_path):
    learner = navmem.train_behaviour("loop", REGISTRY["curve_turn_left"], 60, seed=2, every=20, keep_best=2)
    assert learner.kept is not None
    learner.q = learner.q + 1.0                   # the learning table, now unlike the kept one
    lab.save_learner(tmp_path / "l.npz", learner)
    shown = lab.plot_q_tables(tmp_path / "l.npz", states="all").axes[0].images[0].get_array()
    assert np.array_equal(np.asarray(shown), learner.kept["q"].reshape(-1, len(navmem.ACTIONS)))


# -- the Processing Image Module --------------------------------------------------

def test_the_three_pictures_are_written(pim, tmp_path):
    from PIL import Image
    r = lab.evaluate_pim(pim, per_region=2)
    paths = [lab.plot_codebooks(pim, tmp_path / "codebooks.png"),
             lab.plot_confusion(r, tmp_path / "confusion.png"),
             lab.plot_view_classes(pim, n=30, path=tmp_path / "views.png")]
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.width > 500
    d = lab.view_class_map(pim, "5", n=20)
    assert d["heading"].shape == d["wall_distance"].shape == d["view_class"].shape == (20,)
    assert (d["wall_distance"] > 0.1).all() and (np.abs(d["heading"]) <= 180).all()


# -- the command line -------------------------------------------------------------

def test_show_writes_every_picture(tmp_path, learner, pim_file):
    lab.save_learner(tmp_path / "right.npz", learner)
    for args, name in ((("qtables", str(tmp_path / "right.npz")), "q.png"),
                       (("codebooks", str(pim_file)), "cb.png"),
                       (("views", str(pim_file)), "v.png"),
                       (("trace", "curve_turn_left", "--map", "loop", "--iterations", "40"), "t.png")):
        out = run("show", *args, "-o", str(tmp_path / name))
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip().endswith(f"wrote {(tmp_path / name).resolve()}")
        assert png_size((tmp_path / name).read_bytes())[0] > 300
    assert "real and" in out.stdout and "planning updates of curve_turn_left's table" in out.stdout


# -- the paper's Figures 4-8: dots, one running mean, shared axes ----------------------

def test_running_mean_against_the_obvious_loop():
    values = np.random.default_rng(0).normal(size=37)
    for window in (1, 5, 20, 50):
        slow = [np.mean(values[max(0, k + 1 - window):k + 1]) for k in range(len(values))]
        assert np.allclose(lab.running_mean(values, window), slow)


def test_the_paper_figures_share_their_axes_and_say_when_testing_touched_no_wall(tmp_path, monkeypatch):
    act = lambda reward, contacts: navmem.Activation("b", "1", "west", "east", 5, reward, contacts, "right_region")
    rng = np.random.default_rng(1)
    cross = [act(float(r), int(c)) for r, c in zip(rng.normal(0, 10, 300), rng.integers(0, 30, 300))]
    right = [act(float(r), 0) for r in rng.normal(-20, 5, 120)]
    test = [act(10.0, 0) for _ in range(40)]
    drawn = {}
    real = lab.plots.plot_activations

    def spy(acts, path, title, what, window, xlim, ylim, note):
        fig = real(acts, None, title, what, window, xlim, ylim, note)
        drawn[Path(path).name] = (fig.axes[0].get_xlim(), fig.axes[0].get_ylim(), fig.axes[0].get_title(), window)
        return real(acts, path, title, what, window, xlim, ylim, note)

    monkeypatch.setattr(lab.plots, "plot_activations", spy)
    paths = lab.plot_paper_figures(tmp_path, cross, test, right)
    assert sorted(paths) == sorted(drawn) and all(p.is_file() for p in paths.values())
    fig = {k[:4]: v for k, v in drawn.items()}
    assert fig["fig4"][0] == fig["fig5"][0] == fig["fig8"][0] == (0.5, 300.5)          # learning: one x range
    assert fig["fig6"][0] == fig["fig7"][0] == (0.5, 40.5)                             # testing: another
    assert fig["fig4"][1] == fig["fig6"][1] == fig["fig8"][1]                          # rewards: one y range
    assert fig["fig5"][1] == fig["fig7"][1] and fig["fig7"][1][1] > 29                 # contacts: one y range
    assert fig["fig8"][1][0] < min(a.reward for a in right)
    assert len({v[3] for v in drawn.values()}) == 1                                    # one smoothing
    assert "no test activation touched a wall (0 of 40)" in fig["fig7"][2]
