"""Every tutorial runs as a script, on its own, on the test suite's budget (NAVMEM_BUDGET=test: the
least that runs every cell), and writes its figures where it is told; each opens with its idea (its
set-up is one import of tutorials/tutorial.py) and ends with exercises."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import navmem

ROOT = Path(navmem.__file__).resolve().parent
TUTORIALS = sorted((ROOT / "tutorials").glob("t[0-9][0-9]_*.py"))
sys.path.insert(0, str(ROOT / "docs"))
import navmem_docs  # noqa: E402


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
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg", NAVMEM_OUT=str(tmp_path), NAVMEM_BUDGET="test")
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=180)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-3000:]
    assert list(tmp_path.glob("*.png")), "a tutorial writes at least one figure"
    assert out.stdout.count("\n") >= 3, "a tutorial prints the numbers it finds"


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_opens_with_its_idea_and_ends_with_exercises(path):
    """Its first code cell is imports and its sizes, the set-up one import of the shared helper;
    its last cell gives two or three exercises."""
    cells = navmem_docs._cells(path.read_text())
    first = next(text for kind, text in cells if kind == "code")
    assert re.search(r"^from tutorial import ", first, re.M), "the set-up comes from tutorials/tutorial.py"
    assert not re.search(r"NAVMEM_OUT|NAVMEM_BUDGET|def save|mkdir", first), "no set-up of its own"
    assert len([line for line in first.splitlines() if line.strip()]) <= 16, first
    kind, last = cells[-1]
    assert kind == "markdown" and last.startswith("## Exercises"), last[:200]
    assert 2 <= len(re.findall(r"^\d\. ", last, re.M)) <= 3, last


def _helper(tmp_path, budget, code):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tutorials"), NAVMEM_OUT=str(tmp_path / "out"), NAVMEM_BUDGET=budget)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)


def test_the_tutorials_helper_picks_the_budget_and_writes_where_it_is_told(tmp_path):
    code = ("from tutorial import OUT, budget, save\nimport matplotlib\nmatplotlib.use('Agg')\n"
            "import matplotlib.pyplot as plt\nprint(budget(small=1, full=2, test=3), budget(small=1, full=2))\n"
            "save(plt.figure(), 'f.png')")
    for name, shown in (("small", "1 1"), ("full", "2 2"), ("test", "3 1")):
        out = _helper(tmp_path, name, code)
        assert out.returncode == 0 and out.stdout.splitlines()[0] == shown, out.stderr
    assert (tmp_path / "out" / "f.png").is_file()
    bad = _helper(tmp_path, "huge", "import tutorial")
    assert bad.returncode != 0 and "NAVMEM_BUDGET='huge': use 'small' (the default), 'full' or 'test'" in bad.stderr
