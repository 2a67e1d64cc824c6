"""The command line, run as a user would: python -m navmem ..."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

import navmem
import navmem_lab
import navmem_lab as lab

ROOT = Path(navmem.__file__).resolve().parent


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def test_maps_lists_the_bundled_maps_with_region_counts():
    out = run("maps")
    assert out.returncode == 0, out.stderr
    lines = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert set(lines) == set(navmem.bundled_maps())
    assert "18 regions (10 corridor, 5 curve, 2 three-way, 1 four-way)" in lines["paper"]
    assert " 8 regions (4 corridor, 4 curve)" in lines["loop"]


def test_behaviours_lists_the_fifteen_and_where_they_come_from():
    out = run("behaviours")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[-1] == "15 behaviours"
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


@pytest.mark.parametrize("args, words", [
    (("render", "--pose", "0.1", "0.1", "0", "-o", "x.png"), "is inside a wall"),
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


def test_render_into_a_folder_name_is_refused(tmp_path):
    (tmp_path / "adir.png").mkdir()
    out = run("render", "--pose", "4.5", "4.5", "0", "-o", "adir.png", cwd=tmp_path)
    assert out.returncode == 1 and out.stderr.strip() == "navmem: error: adir.png is a folder: give a file name to write"


def test_demo_on_a_map_of_two_separate_loops(tmp_path):
    (tmp_path / "two.txt").write_text("F7F7\nLJLJ\n", encoding="utf-8")
    info = lab.demo(tmp_path / "out", str(tmp_path / "two.txt"), iterations=20, max_steps=30, progress=False)
    assert len(info["regions"]) >= 1 and info["gif"].exists() and info["robot"].startswith("trained")


def test_bench_and_demo_refuse_bad_sizes(tmp_path):
    with pytest.raises(navmem.NavmemError, match=r"bench.stereo_steps = 3000 is out of range: it must be an integer in \[1, 100\]"):
        lab.bench("loop", repeats=1, physics_steps=100, stereo_steps=3000)
    with pytest.raises(navmem.NavmemError, match="bench.repeats = 0"):
        lab.bench("loop", repeats=0)
    with pytest.raises(navmem.NavmemError, match="demo.every = 0"):
        lab.demo(tmp_path, "loop", every=0)


def test_every_command_has_help_with_an_example(capsys):
    commands = [("maps",), ("behaviours",), ("reproduce",), ("ablate",), ("render",), ("demo",), ("bench",),
                ("pim",), ("pim", "train"), ("pim", "eval"), ("pim", "bench"), ("show",), ("show", "qtables"),
                ("show", "codebooks"), ("show", "views"), ("show", "trace"), ("aliasing",), ("sweep",)]
    assert {c[0] for c in commands} == set(navmem_lab.cli._COMMANDS)
    for command in commands:
        with pytest.raises(SystemExit) as done:
            lab.main([*command, "--help"])
        shown = " ".join(capsys.readouterr().out.split())
        assert done.value.code == 0 and f"example: navmem {' '.join(command)}" in shown


def test_bench_api_reports_both_rates():
    rates = lab.bench("loop", repeats=1, physics_steps=300, stereo_steps=30)
    assert set(rates) == {"physics", "stereo"} and rates["physics"] > rates["stereo"] > 0


def test_import_is_light():
    code = "import sys, navmem; print(sorted(m for m in ('matplotlib', 'PIL') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.stdout.strip() == "[]", out.stderr
