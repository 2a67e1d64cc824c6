"""navmem pim train / eval / bench, run as a user would (on tiny budgets)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

import navmem

ROOT = Path(navmem.__file__).resolve().parent


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem", "pim", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "pim.npz"
    out = run("train", "--map", "paper", "--per-region", "10", "--seed", "2", "-o", str(path))
    assert out.returncode == 0, out.stderr
    assert "training views: 180/180 rendered" in out.stderr and "layer 1" in out.stderr   # progress
    assert out.stdout.strip().endswith(str(path.resolve()))
    return path


def test_eval_prints_the_four_figures_first_then_those_anywhere(model, tmp_path):
    out = run("eval", str(model), "--per-region", "3", "--quiet", "--plots", str(tmp_path / "plots"))
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""                                         # --quiet
    lines = out.stdout.splitlines()
    names = ["region label", "region type", "1-NN baseline region label", "1-NN baseline region type"]
    for line, name in zip(lines, names):
        head, value = line.split(": ")
        assert head == name and value.endswith("%") and 0 <= float(value[:-1]) <= 100
    assert lines[4].startswith("region label, robot anywhere, body across a border too (")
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
        out = run(*args)
        assert out.returncode == 1 and message in out.stderr, (args, out.stderr)
        assert len(out.stderr.strip().splitlines()) == 1 and out.stderr.startswith("navmem: error:"), out.stderr


def test_bench_prints_training_time_and_rates():
    out = run("bench", "--per-region", "10", "--pairs", "40", "--quiet")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("training: ") and "region+view: " in lines[1] and "stereo pairs/s" in lines[1]
    assert lines[-1].startswith("1-NN baseline (region only): ")
