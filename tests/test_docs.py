"""The documentation site (docs/): every tutorial goes into the gallery, and the site builds with
warnings as errors (skipped when Sphinx is not installed: the docs extra, `pip install ".[docs]"`)."""
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import navmem

ROOT = Path(navmem.__file__).resolve().parent
sys.path.insert(0, str(ROOT / "docs"))
import navmem_docs  # noqa: E402

TUTORIALS = sorted((ROOT / "tutorials").glob("t[0-9][0-9]_*.py"))


@pytest.mark.parametrize("path", TUTORIALS, ids=lambda p: p.stem)
def test_every_tutorial_goes_into_the_gallery_with_its_title(path, tmp_path):
    copy = navmem_docs.gallery_copy(path, tmp_path)
    text = copy.read_text()
    title = re.match(r'"""\n(Tutorial \d+\b.*)\n(=+)\n', text)
    assert title and len(title.group(2)) >= len(title.group(1)), text[:300]
    compile(text, str(copy), "exec")                           # still the same Python
    assert "# %% [markdown]" not in text
    conf = (ROOT / "docs" / "conf.py").read_text()
    pattern = re.search(r'"filename_pattern": os.environ.get\("NAVMEM_DOCS_RUN", r"(.+?)"\)', conf).group(1)
    assert re.search(pattern, path.name)                      # the gallery runs every tutorial


def test_markdown_becomes_restructured_text():
    rst = navmem_docs.markdown_to_rst("## The `q_update`\nSee [Gym](https://gymnasium.farama.org):\n- one\n- two\n\n"
                                      "| a | b |\n|---|---|\n| 1 | `x` |\n")
    assert "The ``q_update``\n----------------" in rst
    assert "`Gym <https://gymnasium.farama.org>`__:\n\n- one\n- two" in rst
    assert ".. list-table::" in rst and "   * - 1\n     - ``x``" in rst
    quote = navmem_docs.markdown_to_rst("The paper:\n\n> the reference vector is\n> modified `so`\n\nThen.\n")
    assert "The paper:\n\n   the reference vector is\n   modified ``so``\n\nThen." in quote      # a block quote
    assert ":scale: 100" in navmem_docs.markdown_to_rst("![a map](map.png)\n")           # linked to its full size


READING_ORDER = ("Start", "Maps and the world", "The image module", "Behaviours", "Learning", "Where am I",
                 "Gymnasium", "For instructors", "Reference")


def test_the_index_lists_every_page_in_reading_order():
    """An explicit toctree per part, in the order of the data flow (the sidebar and the "next" links
    follow it); every guide page is in one of them, by name (no pattern), getting started first."""
    index = (ROOT / "docs" / "index.rst").read_text()
    parts = re.findall(r"\.\. toctree::\n((?:   :.*\n)*)\n((?:   \S.*\n)+)", index)
    captions = [re.search(r":caption: (.*)", options).group(1) for options, _ in parts]
    assert captions == list(READING_ORDER)
    entries = [line.strip() for _, body in parts for line in body.splitlines()]
    assert entries[0] == "guide/getting-started" and "tutorials/index" in entries
    assert entries.index("api/navmem") > entries.index("guide/instructors") > entries.index("guide/gymnasium")
    assert "guide/*" not in entries, "no alphabetical glob of the whole guide"
    assert ":glob:" not in index and not any("*" in entry for entry in entries)
    for page in (ROOT / "docs" / "guide").glob("*.rst"):
        assert f"guide/{page.stem}" in entries, f"{page.name} is in no toctree"


@pytest.mark.skipif(not (importlib.util.find_spec("sphinx") and importlib.util.find_spec("sphinx_gallery")),
                    reason="the docs extra (Sphinx, sphinx-gallery) is not installed")
def test_the_site_builds_with_warnings_as_errors(tmp_path):
    """Every page, with warnings as errors; tutorial 1 runs (small budget) and shows its figure, the
    others are shown without running (NAVMEM_DOCS_RUN), so that the build takes seconds."""
    env = dict(os.environ, NAVMEM_DOCS_RUN="t01_", NAVMEM_BUDGET="small", MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                          str(ROOT / "docs"), str(tmp_path)], capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    for path in TUTORIALS:
        page = tmp_path / "tutorials" / f"{path.stem}.html"
        assert page.is_file() and f"{path.stem}.ipynb" in page.read_text()      # with its notebook
    t01 = (tmp_path / "tutorials" / "t01_world.html").read_text()
    link = re.search(r'<a class="[^"]*image-reference[^"]*" href="([^"]+)"><img[^>]*sphx_glr_t01_world_001.png', t01)
    assert link and (tmp_path / "tutorials" / link.group(1)).is_file(), "a figure opens full size on a click"
    assert "<blockquote>" in (tmp_path / "tutorials" / "t03_lvq2.html").read_text(), "the paper's quote renders"
    assert "furo" in (tmp_path / "index.html").read_text()
    api = (tmp_path / "api" / "navmem.html").read_text()
    for section in ("1. Map", "4. Processing Image Module", "5. Learning core", "8. Coordinator"):
        assert section in api
    assert 'id="navmem.q_update"' in api and 'id="navmem.lvq2_update"' in api
    assert "new empty dictionary" not in api and "Built-in immutable sequence" not in api   # constants say their meaning
    assert 'id="navmem_lab.envs.PerceptObservation"' in (tmp_path / "api" / "lab.html").read_text()
    for page in (ROOT / "docs" / "guide").glob("*.rst"):
        assert (tmp_path / "guide" / f"{page.stem}.html").is_file()


def test_the_readme_is_short_and_every_python_snippet_in_it_runs(tmp_path):
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200
    assert "python -m pip install . && navmem demo\npython -m pip install \".[test]\" && python -m pytest" in readme
    snippets = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(snippets) >= 3 and any('if __name__ == "__main__":' in s for s in snippets)
    for k, code in enumerate(snippets):
        script = tmp_path / f"snippet{k}.py"
        script.write_text(code)
        out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                             env=dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg"))
        assert out.returncode == 0, f"README snippet {k}:\n{code}\n{out.stderr[-3000:]}"
    for link in re.findall(r"\]\((docs/[^)]+)\)", readme):
        assert (ROOT / link).is_file(), link


def test_the_guides_figures_match_their_saved_runs():
    """Every decimal and percentage a marked passage of the guide quotes is in the saved run it names
    (docs/navmem_docs.py: `.. saved-run: FILE; made by: COMMAND` ... `.. end-saved-run`)."""
    pages = sorted((ROOT / "docs" / "guide").glob("*.rst"))
    passages = [(p.name, *x) for p in pages for x in navmem_docs.saved_run_passages(p.read_text(encoding="utf-8"))]
    assert len(passages) >= 3 and sum(len(navmem_docs.quoted_figures(x[3])) for x in passages) >= 50
    for page in pages:
        assert navmem_docs.stale_figures(page, ROOT / "docs") == [], page.name
    out = subprocess.run([sys.executable, str(ROOT / "docs" / "navmem_docs.py"), "saved-runs"], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0 and "learning-curves.rst: 55 figures from docs/learning/report.md" in out.stdout


def test_a_figure_that_differs_from_its_saved_run_is_caught(tmp_path):
    (tmp_path / "guide").mkdir()
    (tmp_path / "run.md").write_text("success 0.91 [0.83, 0.97]; ΔAUC −0.035; 94% of tasks\n")
    page = tmp_path / "guide" / "p.rst"
    page.write_text("Intro 0.5.\n\n.. saved-run: run.md; made by: navmem curves -o x\n\n"
                    "It reached 0.91 [0.83, 0.98], −0.035 and +0.91, in 94% of tasks.\n\n.. end-saved-run\n\n"
                    ".. saved-run: gone.md; made by: navmem reproduce\n\n1.5\n\n.. end-saved-run\n")
    assert navmem_docs.quoted_figures("0.91 [0.83, 0.98], −0.035, +0.107 and 94%") == \
        ["0.91", "0.83", "0.98", "−0.035", "+0.107", "94%"]
    assert navmem_docs.stale_figures(page, tmp_path) == [("run.md", "0.98"), ("gone.md", None)]
