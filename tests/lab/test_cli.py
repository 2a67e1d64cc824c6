"""navmem_lab.cli: the command line, run as a user would (python -m navmem_lab ...) and in this process:
every command, its help and an example; every user error is one line and a non-zero exit, nothing
written; navmem pim train / eval / bench on tiny budgets."""
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import ENV, PLUGIN_PROBLEMS, cli, install_plugins
from PIL import Image

import navmem
import navmem_lab
import navmem_lab as lab

ROOT = Path(navmem.__file__).resolve().parent


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem_lab", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def run_pim(*args, cwd=None):
    """``navmem pim ...`` in a process of its own."""
    return run("pim", *args, cwd=cwd)


# -- the commands -----------------------------------------------------------------

def test_maps_lists_the_bundled_maps_with_region_counts():
    out = run("maps")
    assert out.returncode == 0, out.stderr
    lines = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert set(lines) == set(navmem.bundled_maps())
    assert "18 regions (10 corridor, 5 curve, 2 three-way, 1 four-way)" in lines["paper"]
    assert " 8 regions (4 corridor, 4 curve)" in lines["loop"]


def test_behaviours_lists_the_sixteen_and_where_they_come_from():
    out = run("behaviours")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[-1] == "16 behaviours"
    assert "dead_end" in next(line for line in lines if line.startswith("turn_back"))
    corridor = next(line for line in lines if line.startswith("cross_corridor"))
    assert "corridor" in corridor and "at sight" in corridor and "navmem_behaviours.cross_corridor" in corridor


def test_render_writes_a_png(tmp_path):
    out = run("render", "--map", "paper", "--pose", "4.5", "4.5", "90", "-o", str(tmp_path / "view.png"))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"wrote {(tmp_path / 'view.png').resolve()}"
    with Image.open(tmp_path / "view.png") as im:
        assert im.format == "PNG" and im.width > 800


def test_demo_writes_a_gif_and_a_png(tmp_path):
    out = run("demo", "-o", str(tmp_path / "d"), "--steps", "60", "--quiet")
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    with Image.open(tmp_path / "d" / "demo.gif") as im:
        assert im.is_animated and im.n_frames >= 8
        frames = im.n_frames
    with Image.open(tmp_path / "d" / "demo.png") as im:
        assert im.format == "PNG"
    assert out.stdout.startswith("a robot loaded from paper-robot.npz did not reach region 16 from 1 in 60 steps")
    assert f"wrote {(tmp_path / 'd' / 'demo.gif').resolve()} ({frames} frames)" in out.stdout


def test_navmem_behaviours_lists_the_good_and_names_the_broken(tmp_path):
    install_plugins(tmp_path)
    out = subprocess.run([sys.executable, "-m", "navmem_lab", "behaviours"], capture_output=True, text=True,
                         env=dict(ENV, PYTHONPATH=f"{ROOT}{os.pathsep}{tmp_path}"), timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1] == f"17 behaviours, {len(PLUGIN_PROBLEMS)} broken plugins"
    assert any(line.startswith("wiggle ") for line in out.stdout.splitlines())
    errors = out.stderr.strip().splitlines()
    assert len(errors) == len(PLUGIN_PROBLEMS) and "Traceback" not in out.stderr
    for name in PLUGIN_PROBLEMS:
        assert sum(f"broken behaviour plugin studentplugins.{name} " in line for line in errors) == 1


# -- help -------------------------------------------------------------------------

def test_every_command_has_help_with_an_example(capsys):
    commands = [("maps",), ("behaviours",), ("reproduce",), ("ablate",), ("render",), ("demo",), ("bench",),
                ("pim",), ("pim", "train"), ("pim", "eval"), ("pim", "bench"), ("show",), ("show", "qtables"),
                ("show", "codebooks"), ("show", "views"), ("show", "trace"), ("aliasing",), ("sweep",),
                ("localisation",), ("upper",), ("play",), ("curves",)]
    assert {c[0] for c in commands} == set(navmem_lab.cli._COMMANDS)
    for command in commands:
        with pytest.raises(SystemExit) as done:
            lab.main([*command, "--help"])
        shown = " ".join(capsys.readouterr().out.split())
        assert done.value.code == 0 and f"example: navmem {' '.join(command)}" in shown


def commands(parser, path=()):
    """Every command and subcommand of the parser, as argument lists."""
    import argparse
    found = [list(path)]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found += commands(sub, (*path, name))
    return found


COMMANDS = commands(navmem_lab.cli._build_parser())


def test_the_parser_has_the_commands_we_know():
    assert {" ".join(c) for c in COMMANDS} >= {"", "maps", "behaviours", "reproduce", "ablate", "render", "demo",
                                               "bench", "pim", "pim train", "pim eval", "pim bench"}


@pytest.mark.parametrize("command", COMMANDS, ids=[" ".join(c) or "navmem" for c in COMMANDS])
def test_every_command_has_help(command):
    code, out, err = cli(*command, "--help")
    assert code == 0 and err == ""
    assert out.startswith("usage: navmem" + "".join(f" {c}" for c in command))
    assert "example: navmem" in out


# -- user errors: one line, a non-zero exit, nothing written ----------------------

@pytest.mark.parametrize("args, words", [
    (("render", "--pose", "0.1", "0.1", "0", "-o", "x.png"), "is off the map, inside a wall"),
    (("render", "--pose", "1e308", "1", "0", "-o", "x.png"), "(the map spans x 0 to 9 m, y 0 to 9 m)"),
    (("demo", "--keep-best", "-1", "--train"), "demo.keep_best = -1 is out of range"),
    (("sweep", "memory", "--scheduler", "not a url"), "the scheduler address 'not a url' is not one"),
    (("render", "--map", "atlantis", "--pose", "1", "1", "0", "-o", "x.png"), "no map 'atlantis'"),
    (("render", "--pose", "4.5", "4.5", "0", "-o", "x.jpg"), "the output must be a .png file"),
    (("render", "--pose", "4.5", "4.5", "0", "-o", "no/such/folder/x.png"),
     "cannot write no/such/folder/x.png: the folder no/such/folder does not exist"),
    (("demo", "--seed", "-1"), "demo.seed = -1 is out of range"),
    (("bench", "--repeats", "9" * 400), "bench.repeats = 999"),
    (("render", "--map", "/dev/zero", "--pose", "1", "1", "0", "-o", "x.png"), "'/dev/zero' is not a regular file"),
    (("demo", "--steps", "0"), "demo.steps = 0 is out of range"),
    (("bench", "--repeats", "0"), "bench.repeats = 0 is out of range"),
    (("fly",), "invalid choice: 'fly'"),
    (("render", "--pose", "1", "x", "0", "-o", "a.png"), "invalid float value: 'x'"),
])
def test_user_errors_exit_non_zero_with_one_line(tmp_path, args, words):
    out = run(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert words in out.stderr and "Traceback" not in out.stderr
    assert not list(tmp_path.iterdir())                   # nothing written on a failure


def test_demo_into_a_file_is_refused_before_any_robot_is_loaded(tmp_path, monkeypatch):
    (tmp_path / "afile.csv").write_text("mine")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("navmem_lab.demos.load_robot", lambda *a, **k: pytest.fail("the robot was loaded first"))
    code, _, err = cli("demo", "-o", "afile.csv")
    assert code == 1 and err.strip() == "navmem: error: demo: afile.csv is a file; give a folder to write the " \
        "demo's pictures into" and (tmp_path / "afile.csv").read_text() == "mine"


def test_render_into_a_folder_name_is_refused(tmp_path):
    (tmp_path / "adir.png").mkdir()
    out = run("render", "--pose", "4.5", "4.5", "0", "-o", "adir.png", cwd=tmp_path)
    assert out.returncode == 1 and out.stderr.strip() == "navmem: error: adir.png is a folder: give a file name to write"


@pytest.mark.parametrize("args, words", [
    (("show", "qtables", "nothing.npz"), "nothing.npz: no such file"),
    (("show", "trace", "fly_away"), "no behaviour 'fly_away'"),
    (("show", "codebooks", "pim.npz", "-o", "cb.jpg"), "the output must be a .png file"),
    (("show", "views", "pim.npz", "-o", "no/where/v.png"), "the folder no/where does not exist"),
    (("aliasing", "--map", "atlantis"), "no map 'atlantis'"),
    (("aliasing", "--arcs", "0"), "aliasing.arcs = 0 is out of range"),
    (("aliasing", "--upper", "--map", "atlantis"), "no map 'atlantis'"),
    (("aliasing", "--upper", "--arcs", "4"), "--arcs cannot go with --upper"),
    (("aliasing", "--upper", "--behaviours", "cross_corridor"), "--behaviours cannot go with --upper"),
    (("aliasing", "--upper", "--map", "loop", "-o", "up.png"), "with --upper there is no plot; -o writes the text"),
    (("aliasing", "--upper", "--map", "loop", "-o", "no/up.txt"), "the folder no does not exist"),
    (("localisation", "--seeds", "0"), "localisation.seeds = 0 is out of range"),
    (("localisation", "--robot", "nothing.npz"), "nothing.npz: no such file"),
    (("demo", "--robot", "robot.txt"), "a robot file must end in .npz"),
    (("curves", "--upper", "20", "--map", "loop", "-o", "up"), "map 'loop' has no bundled robot (models/loop-robot.npz)"),
    (("curves", "--upper", "20", "--region-frames", "0", "-o", "up"), "curves.region_frames = 0 is out of range"),
    (("curves", "dyna", "--map", "maze", "-o", "up"), "--map only goes with --upper"),
    (("curves", "dyna", "--region-frames", "2", "-o", "up"), "--region-frames only goes with --upper"),
    (("localisation", "--views", "entry", "--trajectory-tasks", "50"), "--trajectory-tasks only goes with --views trajectory"),
])
def test_show_and_aliasing_errors_are_one_line(tmp_path, args, words):
    out = run(*args, cwd=tmp_path)
    assert out.returncode != 0
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert words in out.stderr and "Traceback" not in out.stderr
    assert not list(tmp_path.iterdir())


def test_aliasing_upper_writes_the_text_it_prints(tmp_path):
    out = tmp_path / "up.txt"
    out.write_text("an older run\n")
    code, printed, err = cli("aliasing", "--upper", "--map", "loop", "-o", out)
    assert code == 0, err
    assert printed.startswith("map loop: 16 places (region, side entered by), 12 classes of region; region crossings")
    assert printed == out.read_text() + f"wrote {out.resolve()}\n"            # the old text replaced whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["up.txt"]           # no temporary file left


@pytest.mark.parametrize("args, words", [
    (("--tasks", "0"), "localisation.tasks = 0 is out of range"),
    (("--localise", "0"), "localisation.localise = 0 is out of range"),
    (("--maps", "paper", "nosuch"), "no map 'nosuch'"),
    (("--maps", "paper", "paper"), "localisation: map 'paper' is given twice"),
    (("--seeds", "0"), "localisation.seeds = 0 is out of range"),
])
def test_localisation_checks_its_options_and_maps_before_loading_the_robot(monkeypatch, tmp_path, args, words):
    monkeypatch.setattr("navmem_lab.cli.load_robot", lambda *a, **k: pytest.fail("the robot was loaded first"))
    code, printed, err = cli("localisation", *args, "-o", tmp_path / "loc.md")
    assert code == 1 and err.startswith("navmem: error: ") and words in err
    assert len(err.splitlines()) == 1 and not list(tmp_path.iterdir())


@pytest.fixture(scope="module")
def junk(tmp_path_factory, models):
    """Files a user might wrongly give: malformed maps, foreign and damaged model files."""
    d = tmp_path_factory.mktemp("junk")
    (d / "bad.txt").write_text("F-7\n|.|\nL-7\n", encoding="utf-8")
    (d / "binary.txt").write_bytes(bytes(range(256)))
    (d / "utf16.txt").write_bytes("F-7\n|.|\nL-J\n".encode("utf-16-le"))
    (d / "huge.txt").write_bytes(b"F-7\n" * 400_000)
    np.savez(d / "foreign.npz", weights=np.zeros(3))
    (d / "empty.npz").write_bytes(b"")
    (d / "cut.npz").write_bytes(models["pim"][0].read_bytes()[:5000])
    (d / "afolder.npz").mkdir()
    (d / "learner.npz").write_bytes(models["learner"][0].read_bytes())
    (d / "stamped").mkdir()
    (d / "stamped" / "run.json").write_text("{damaged")
    (d / "afile").write_text("")
    return d


RENDER = ("--pose", "1", "1", "0", "-o", "x.png")
USER_ERRORS = [
    ((), "the following arguments are required: COMMAND"),
    (("fly",), "invalid choice: 'fly'"),
    (("maps", "--colour"), "unrecognized arguments: --colour"),
    (("render", "--map", "{junk}/bad.txt", *RENDER), "bad.txt, line 2, column 3: '│' opens to the south"),
    (("render", "--map", "{junk}/binary.txt", *RENDER), "binary.txt, line 1, column 1: this is binary data"),
    (("render", "--map", "{junk}/utf16.txt", *RENDER), "utf16.txt, line 1, column 2: this is binary data"),
    (("render", "--map", "{junk}/huge.txt", *RENDER), "huge.txt, line 250001, column 1: the map goes on past"),
    (("render", "--map", "{junk}", *RENDER), "is not a regular file"),
    (("render", "--pose", "nan", "1", "0", "-o", "x.png"), "is not finite"),
    (("render", "--pose", "4.5", "4.5"), "expected 3 arguments"),
    (("demo", "--map", "{junk}/bad.txt"), "bad.txt, line 2, column 3"),
    (("demo", "--steps", "-5"), "demo.steps = -5 is out of range"),
    (("bench", "--map", "{junk}/bad.txt"), "bad.txt, line 2, column 3"),
    (("bench", "--soak", "--steps", "0"), "soak.physics_steps = 0 is out of range: it must be an integer in [1, inf)"),
    (("bench", "--soak", "--rendered", "-1"), "soak.rendered_steps = -1 is out of range"),
    (("bench", "--repeats", "many"), "invalid int value: 'many'"),
    (("pim",), "the following arguments are required: SUBCOMMAND"),
    (("pim", "eval", "{junk}/missing.npz"), "missing.npz: no such file"),
    (("pim", "eval", "{junk}/foreign.npz"), "foreign.npz: not a navmem Processing Image Module"),
    (("pim", "eval", "{junk}/learner.npz"), "learner.npz: is a navmem behaviour's learned table file"),
    (("pim", "eval", "{junk}/empty.npz"), "empty.npz: is empty"),
    (("pim", "eval", "{junk}/cut.npz"), "cut.npz: cannot be read as an .npz file"),
    (("pim", "eval", "{junk}/afolder.npz"), "afolder.npz: is a folder"),
    (("pim", "eval", "{junk}/bad.txt"), "bad.txt: cannot be read as an .npz file"),
    (("pim", "train", "--per-region", "0", "-o", "p.npz"), "PIMDataSettings.per_region = 0 is out of range"),
    (("pim", "train", "--seed", "-1", "-o", "p.npz"), "train_pim.seed = -1 is out of range"),
    (("pim", "train", "--layer2", "winners", "-o", "p.npz"), "invalid choice: 'winners'"),
    (("pim", "train", "-o", "{junk}/afolder.npz"), "afolder.npz is a folder"),
    (("pim", "train", "--map", "{junk}/bad.txt", "-o", "p.npz"), "bad.txt, line 2, column 3"),
    (("ablate", "memory", "--behaviours", "fly"), "no behaviour 'fly'; the behaviours are"),
    (("ablate", "memory", "--behaviours", "cross_corridor"), "does not use the turned angle"),
    (("ablate", "dyna", "--seeds", "0"), "ablate.seeds = 0 is out of range"),
    (("ablate", "dyna", "--iterations", "0"), "ablate.iterations = 0 is out of range"),
    (("ablate", "teleport"), "invalid choice: 'teleport'"),
    (("reproduce", "--seed", "-2"), "reproduce.seed = -2 is out of range"),
    (("reproduce", "-o", "{junk}/afile"), "afile is a file"),
    (("pim", "train", "-o", "{junk}/learner.npz"), "learner.npz: is a navmem behaviour's learned table file; "
                                                    "refusing to write a Processing Image Module over it"),
    (("pim", "train", "-o", "{junk}/foreign.npz"), "foreign.npz: is not a navmem model file; refusing"),
    (("demo", "--robot", "{junk}/missing.npz"), "missing.npz: no such file"),
    (("demo", "--robot", "{junk}/learner.npz"), "is a navmem behaviour's learned table file, not a trained robot"),
    (("demo", "--robot", "{junk}/cut.npz"), "cut.npz: cannot be read as an .npz file"),
    (("demo", "--save-robot", "{junk}/learner.npz"), "refusing to write a trained robot over it"),
    (("demo", "--train", "--robot", "{junk}/learner.npz"), "not both"),
    (("reproduce", "-o", "{junk}/stamped", "--quick"), "run.json is not a navmem run stamp"),
]


@pytest.mark.parametrize("args, words", USER_ERRORS, ids=[" ".join(a) or "(nothing)" for a, _ in USER_ERRORS])
def test_a_user_error_is_one_line_and_a_non_zero_exit(junk, args, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    listing = sorted(junk.rglob("*"))
    code, out, err = cli(*(a.format(junk=junk) for a in args))
    assert code not in (0, None)
    assert len(err.strip().splitlines()) == 1 and err.startswith("navmem"), err
    assert words in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir()) and sorted(junk.rglob("*")) == listing     # nothing written


@pytest.mark.parametrize("args, words", [
    (("render", "--map", "{junk}/bad.txt", *RENDER), "bad.txt, line 2, column 3"),
    (("pim", "eval", "{junk}/learner.npz"), "is a navmem behaviour's learned table file"),
    (("ablate", "memory", "--behaviours", "curve_turn_right", "fly"), "no behaviour 'fly'"),
])
def test_a_user_error_in_a_real_process_is_one_line_too(junk, args, words, tmp_path):
    out = subprocess.run([sys.executable, "-m", "navmem_lab", *(a.format(junk=junk) for a in args)], cwd=tmp_path,
                         capture_output=True, text=True, env=ENV, timeout=120)
    assert out.returncode == 1 and out.stdout == ""
    assert out.stderr.startswith("navmem: error: ") and len(out.stderr.splitlines()) == 1, out.stderr
    assert words in out.stderr


# -- navmem pim train / eval / bench, on tiny budgets -----------------------------

@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "pim.npz"
    out = run_pim("train", "--map", "paper", "--per-region", "10", "--seed", "2", "-o", str(path))
    assert out.returncode == 0, out.stderr
    assert "training views: 180/180" in out.stderr and "layer 1" in out.stderr   # progress
    assert out.stdout.strip().endswith(str(path.resolve()))
    return path


def test_eval_prints_the_class_of_region_beside_the_baseline_then_each_class(model, tmp_path):
    out = run_pim("eval", str(model), "--per-region", "3", "--quiet", "--plots", str(tmp_path / "plots"))
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""                                         # --quiet
    lines = out.stdout.splitlines()
    assert lines[0].startswith("class of region (on entering a region, facing in; ")
    assert lines[1].startswith("1-NN baseline class of region: ")
    for line in lines[:2]:
        value = line.rsplit(": ", 1)[1]
        assert value.endswith("%") and 0 <= float(value[:-1]) <= 100
    classes = navmem_lab.load_pim(model).classes
    assert [line.split(":")[0].strip() for line in lines[2:2 + len(classes)]] == list(classes)
    assert "held-out views of seed 3" in out.stdout and "trained with seed 2" in out.stdout
    for name in ("codebooks", "confusion", "view-classes"):
        with Image.open(tmp_path / "plots" / f"{name}.png") as im:
            assert im.format == "PNG"


def test_errors_are_one_line_and_exit_non_zero(model, tmp_path):
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    for args, message in [(("eval", str(tmp_path / "nope.npz")), "nope.npz: no such file"),
                          (("eval", str(tmp_path / "junk.npz")), "junk.npz: cannot be read"),
                          (("eval", str(model), "--seed", "2"), "other than the training seed 2"),
                          (("train", "-o", str(tmp_path / "no" / "dir.npz"), "--per-region", "10", "--quiet"),
                           "does not exist"),
                          (("train", "--map", "atlantis", "-o", str(tmp_path / "x.npz")), "no map 'atlantis'")]:
        out = run_pim(*args)
        assert out.returncode == 1 and message in out.stderr, (args, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1 and out.stderr.startswith("navmem: error:"), out.stderr


def test_bench_prints_training_time_and_rates():
    out = run_pim("bench", "--per-region", "10", "--pairs", "40", "--quiet")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("training: ") and "region+view: " in lines[1] and "stereo pairs/s" in lines[1]
    assert lines[-1].startswith("1-NN baseline (region only): ")


# -- Ctrl-C anywhere: one line, what was kept, the command that resumes ----------------

def test_ctrl_c_at_random_moments_gives_one_line_and_the_command_that_resumes(tmp_path):
    """Ten Ctrl-Cs (SIGINT to the whole process group, as a terminal sends it) at seeded random moments
    of a quick reproduce and of a sweep on two worker processes, resumed into the same folder each time.
    The sweep (2,000 runs, each about 0.1 s) is far longer than its five runs together, so each is stopped
    mid-way, even on a machine twice as quick; the quick reproduce may end before a late one, but not
    before the first two."""
    import random
    import signal
    rng = random.Random(14)
    commands = [["reproduce", "--quick", "--workers", "2", "-o", str(tmp_path / "run")],
                ["sweep", "memory", "--behaviours", "curve_turn_right", "--seeds", "1000", "--iterations", "300",
                 "--tests", "3", "--workers", "2", "-o", str(tmp_path / "rows.csv")]]
    said, stopped = [], []
    for k in range(10):
        args = commands[k % 2]
        proc = subprocess.Popen([sys.executable, "-m", "navmem_lab", *args], env=ENV, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, start_new_session=True)
        first = proc.stderr.readline()                 # past Python's imports: the command has started
        while k == 0 and "behaviours " not in first:   # the first try: once a behaviour has its checkpoint
            first += proc.stderr.readline()
        rows = tmp_path / "rows.csv"
        while k == 1 and proc.poll() is None and (not rows.exists() or rows.read_text().count("\n") < 2):
            time.sleep(0.02)                            # the first sweep: once a row is kept (to resume)
        time.sleep(rng.uniform(0.0, 3.0) if k % 2 == 0 else rng.uniform(0.0, 2.5))      # reproduce --quick: 12 s
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        err = first + err
        said.append(err)
        assert "Traceback" not in err and "Error" not in err, err
        stopped.append(proc.returncode == 130)
        if proc.returncode == 0:                        # it ended before the signal came
            continue
        assert proc.returncode == 130, err
        last = err.strip().splitlines()[-1]
        assert [line for line in err.splitlines() if line.startswith("navmem:")] == [last], err
        assert last.startswith("navmem: interrupted; kept ") and last.endswith("navmem " + " ".join(args)), last
        assert ("to resume, run: " in last) == (" kept nothing" not in last), last
        if k == 0:
            assert "behaviours' checkpoints in" in last and "to resume, run: navmem reproduce" in last, last
            assert "] estimated time: about " in first.splitlines()[0], first       # before any work
    assert all(stopped[1::2]) and all(stopped[0:4:2]), stopped
    told = " ".join(said)
    assert "resuming the run in" in told, told         # a resumed run says so
    assert "resuming from" in told, told


def test_a_plugin_named_as_a_built_in_is_one_line_and_version_and_maps_import_no_plugin(tmp_path):
    pkg, info = tmp_path / "copycat", tmp_path / "copycat-0.1.dist-info"
    pkg.mkdir()
    info.mkdir()
    (pkg / "__init__.py").write_text("")
    marker = tmp_path / "imported"
    (pkg / "cross.py").write_text(f"open({str(marker)!r}, 'w').close()\nNAME = 'cross_corridor'\n"
                                  "REGION_KINDS = ('corridor',)\nINPUTS = ('class_of_contact',)\nEXIT = 'straight'\n"
                                  "ENDS = 'region_left'\n")
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: copycat\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[navmem.behaviours]\ncross = copycat.cross\n")
    env = dict(ENV, PYTHONPATH=f"{ROOT}{os.pathsep}{tmp_path}")
    for command in (["--version"], ["maps"]):
        out = subprocess.run([sys.executable, "-m", "navmem_lab", *command], capture_output=True, text=True,
                             env=env, timeout=120)
        assert out.returncode == 0 and not marker.exists(), (command, out.stderr)
    out = subprocess.run([sys.executable, "-m", "navmem_lab", "behaviours"], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0 and marker.exists(), out.stderr
    assert out.stderr.count("\n") == 1 and "two behaviours are called 'cross_corridor'" in out.stderr
    assert "keeps the name, copycat.cross" in out.stderr and "is skipped" in out.stderr
    cross = next(line for line in out.stdout.splitlines() if line.startswith("cross_corridor "))
    assert "navmem_behaviours.cross_corridor" in cross


CTRL_C_WHILE_IMPORTING = r'''
import os, signal, sys
module = sys.argv[1]


class CtrlC:
    """Ctrl-C at the moment ``module`` is imported (no sleep: the import itself is the cue)."""
    def find_spec(self, name, path=None, target=None):
        if name == module:
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, CtrlC())
sys.argv = [os.path.join(sys.prefix, "bin", "navmem"), *sys.argv[2:]]     # as the console script starts
from navmem_lab.cli import main
sys.exit(main())
'''


@pytest.mark.parametrize("module", ["numpy", "navmem_lab.variants", "navmem_lab.cli"])
def test_ctrl_c_while_the_command_starts_is_one_line_and_130(module):
    out = subprocess.run([sys.executable, "-c", CTRL_C_WHILE_IMPORTING, module, "maps"], capture_output=True,
                         text=True, env=ENV, timeout=120)
    assert out.returncode == 130 and out.stderr == "navmem: interrupted while starting; nothing was done\n", \
        out.stderr[-500:]
    assert out.stdout == ""
