"""Every tutorial runs as a script, on its own, and writes its figures where it is told."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

import navmem

ROOT = Path(navmem.__file__).resolve().parent
TUTORIALS = sorted((ROOT / "tutorials").glob("t[0-9][0-9]_*.py"))


def test_there_are_tutorials():
    assert TUTORIALS


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_runs(path, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", NAVMEM_OUT=str(tmp_path))
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    assert list(tmp_path.glob("*.png")), "a tutorial writes at least one figure"
