"""Sphinx configuration of navmem's documentation site.

Build it (the docs extra installs Sphinx and sphinx-gallery):

    python -m pip install ".[docs]" && python -m sphinx -W -b html docs docs/_build/html

The tutorials run on the small budget (NAVMEM_BUDGET=small) and write their figures into a
folder of the build (NAVMEM_OUT), from which the gallery shows them. NAVMEM_DOCS_RUN, a regular
expression over the tutorials' file names, runs only those (the others are shown, not run);
`-D plot_gallery=0` runs none. The test suite builds the site that way (tests/test_docs.py).
"""

import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(ROOT), str(HERE)]                   # navmem from this checkout, and the build helpers

import navmem_docs  # noqa: E402

import navmem  # noqa: E402

BUILD = HERE / "_build"
os.environ.setdefault("NAVMEM_BUDGET", "small")
os.environ["NAVMEM_OUT"] = str(BUILD / "tutorial-output")
os.environ.setdefault("MPLBACKEND", "Agg")
Path(os.environ["NAVMEM_OUT"]).mkdir(parents=True, exist_ok=True)
for old in Path(os.environ["NAVMEM_OUT"]).glob("*.png"):      # a figure of an earlier build is none of this one's
    old.unlink()

# The tutorials as sphinx-gallery reads them (their Markdown cells as reStructuredText), and the API pages.
GALLERY_SRC = BUILD / "gallery-src"
GALLERY_SRC.mkdir(parents=True, exist_ok=True)
for old in GALLERY_SRC.glob("t[0-9][0-9]_*.py"):
    old.unlink()
for tutorial in sorted((ROOT / "tutorials").glob("t[0-9][0-9]_*.py")):
    navmem_docs.gallery_copy(tutorial, GALLERY_SRC)
shutil.copyfile(ROOT / "tutorials" / "tutorial.py", GALLERY_SRC / "tutorial.py")   # their set-up, imported
(GALLERY_SRC / "README.rst").write_text(
    "Tutorials\n=========\n\nStep-by-step tutorials, one idea each, in the paper's words. Each is a "
    "percent-cell script in ``tutorials/``: run it with ``python tutorials/t01_world.py``, or download it "
    "here as a notebook. Shown here on the small budget (``NAVMEM_BUDGET=small``); "
    "``NAVMEM_BUDGET=full`` gives the paper's.\n", encoding="utf-8")
navmem_docs.api_pages(ROOT, HERE / "api")

project = "navmem"
author = "the navmem authors"
release = version = navmem.__version__
copyright = "the navmem authors"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "sphinx_gallery.gen_gallery"]
exclude_patterns = ["_build", "_static", "navmem_docs.py"]
# Furo: a wide main column whose code blocks scroll sideways instead of being cut, figures that
# shrink to the column and open full size on a click (html_scaled_image_link), the whole toctree in
# the sidebar in reading order with its captions, and "next" and "previous" links in that order.
html_theme = "furo"
html_title = "navmem"
html_static_path = ["_static"]
html_css_files = ["navmem.css"]
autodoc_member_order = "bysource"
autodoc_typehints = "none"
suppress_warnings = ["config.cache"]          # the gallery's scraper is a function: Sphinx cannot pickle it

sphinx_gallery_conf = {
    "examples_dirs": str(GALLERY_SRC),
    "gallery_dirs": "tutorials",
    "filename_pattern": os.environ.get("NAVMEM_DOCS_RUN", r"t\d\d_"),
    "ignore_pattern": r"(^|[\\/])tutorial\.py$",       # the tutorials' set-up is no tutorial
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("matplotlib", navmem_docs.png_scraper),
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "min_reported_time": 1e9,
    "show_memory": False,
    "write_computation_times": False,
}


def setup(app):
    app.connect("autodoc-process-docstring", navmem_docs.literal_if_not_rst)
    return {"parallel_read_safe": False}
