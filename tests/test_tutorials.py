"""Every tutorial runs as a script, on its own, on the small budget, and writes its figures where it is told."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import navmem

ROOT = Path(navmem.__file__).resolve().parent
TUTORIALS = sorted((ROOT / "tutorials").glob("t[0-9][0-9]_*.py"))


def test_there_are_tutorials_numbered_from_one_without_gaps():
    numbers = [int(p.name[1:3]) for p in TUTORIALS]
    assert numbers == list(range(1, len(numbers) + 1)), numbers


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_is_a_notebook_in_percent_cells_and_in_the_docs_gallery(path):
    text = path.read_text()
    assert text.startswith("# %% [markdown]\n# # Tutorial "), "a tutorial opens with a markdown cell and its title"
    assert re.search(r"^# %%$", text, re.M), "and has code cells"
    conf = (ROOT / "docs" / "conf.py").read_text()
    assert 'glob("t[0-9][0-9]_*.py")' in conf, "the docs' gallery takes every tutorial file"
    assert "tutorials/index" in (ROOT / "docs" / "index.rst").read_text(), "and the docs' index lists the gallery"


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_runs(path, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", NAVMEM_OUT=str(tmp_path), NAVMEM_BUDGET="small")
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=180)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    assert list(tmp_path.glob("*.png")), "a tutorial writes at least one figure"
    assert out.stdout.count("\n") >= 3, "a tutorial prints the numbers it finds"
