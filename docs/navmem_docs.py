"""Helpers of the documentation's build (docs/conf.py): the tutorials for sphinx-gallery, their
figures, the API pages by section of navmem.py, and docstrings that are not reStructuredText.

The small part of Markdown the tutorials' text cells use, as reStructuredText for sphinx-gallery.

The tutorials are percent-cell scripts whose text cells are Markdown (`# %% [markdown]`), so that
they read well as notebooks in VS Code or Jupyter; sphinx-gallery reads its text blocks as
reStructuredText and wants the first one to be the module's docstring with a title. gallery_copy()
writes a copy of a tutorial that sphinx-gallery can read: the first text cell as the docstring, the
other text cells as `# %%` blocks, every text translated by markdown_to_rst(); the code as it is.

What is translated: ATX headings (#, ##, ###), `code`, [text](url), ![alt](path), **bold** and
*italic* (the same in both), bullet and numbered lists, pipe tables, fenced code blocks, and
quotations (> lines, as a block quote).
"""

from __future__ import annotations

import io
import os
import re
import shutil
from pathlib import Path

_UNDERLINE = {1: "=", 2: "-", 3: "~", 4: "^"}


def _inline(text: str) -> str:
    """Inline Markdown -> reStructuredText: code, images, links."""
    text = re.sub(r"(?<!`)`([^`]+)`(?!`)", r"``\1``", text)
    text = re.sub(r"\[([^\]]+)\]\(([^)]+)\)", lambda m: f"`{m.group(1)} <{m.group(2)}>`__", text)
    return text


def _table(rows: list) -> list:
    """A pipe table -> a list-table."""
    cells = [[c.strip() for c in row.strip().strip("|").split("|")] for row in rows]
    cells = [row for row in cells if not all(re.fullmatch(r":?-{2,}:?", c) for c in row)]
    out = [".. list-table::", "   :header-rows: 1", ""]
    for row in cells:
        for k, cell in enumerate(row):
            out.append(("   * - " if k == 0 else "     - ") + (_inline(cell) or "\\ "))
    return out + [""]


def markdown_to_rst(text: str) -> str:
    """Translate one text cell (without its comment marks)."""
    lines, out, k = text.splitlines(), [], 0
    while k < len(lines):
        line = lines[k]
        heading = re.match(r"^(#{1,4}) (.*)$", line)
        if line.startswith("```"):
            language = line[3:].strip() or "text"
            out += ["", f".. code-block:: {language}", ""]
            k += 1
            while k < len(lines) and not lines[k].startswith("```"):
                out.append("   " + lines[k])
                k += 1
            out.append("")
        elif heading:
            title = _inline(heading.group(2))
            out += ["", title, _UNDERLINE[len(heading.group(1))] * max(len(title), 3), ""]
        elif line.lstrip().startswith("|"):
            rows = []
            while k < len(lines) and lines[k].lstrip().startswith("|"):
                rows.append(lines[k])
                k += 1
            out += [""] + _table(rows)
            continue
        elif re.match(r"^!\[([^\]]*)\]\(([^)]+)\)", line):
            alt, path = re.match(r"^!\[([^\]]*)\]\(([^)]+)\)", line).groups()
            out += ["", f".. image:: {path}", f"   :alt: {alt}", "   :scale: 100", ""]
        elif line.startswith(">"):                     # a quotation: an indented block, a paragraph per "> " run
            out += [""] if out and out[-1] else []
            while k < len(lines) and lines[k].startswith(">"):
                out.append(("   " + _inline(lines[k][1:].strip())).rstrip())
                k += 1
            out += [""] if k < len(lines) and lines[k].strip() else []
            continue
        else:
            if re.match(r"^(\s*)(- |\d+\. )", line) and out and out[-1].strip() and \
                    not re.match(r"^(\s*)(- |\d+\. )", out[-1]) and not out[-1].startswith("  "):
                out.append("")                           # a list needs a blank line before it
            out.append(_inline(line))
        k += 1
    return "\n".join(out).strip("\n") + "\n"


def _cells(source: str) -> list:
    """[(kind, text)] of a percent-cell script: 'markdown' cells without their '# ' marks, 'code' as is."""
    parts = re.split(r"^# %%(.*)$", source, flags=re.M)
    cells = []
    for header, body in zip(parts[1::2], parts[2::2]):
        if "[markdown]" in header:
            text = "\n".join(line[2:] if line.startswith("# ") else line.lstrip("#") for line in body.splitlines())
            cells.append(("markdown", text.strip("\n")))
        else:
            cells.append(("code", body.strip("\n")))
    return cells


def gallery_copy(tutorial: Path, out_dir: Path) -> Path:
    """Write the sphinx-gallery copy of a tutorial into out_dir (same name); returns its path."""
    cells = _cells(tutorial.read_text(encoding="utf-8"))
    if not cells or cells[0][0] != "markdown":
        raise ValueError(f"{tutorial}: a tutorial opens with a markdown cell and its title")
    title = markdown_to_rst(cells[0][1]).replace('"""', '\\"\\"\\"')
    parts, previous = [f'"""\n{title}"""\n'], "markdown"
    for kind, text in cells[1:]:
        if kind == "markdown":
            rst = markdown_to_rst(text)
            parts.append("# %%\n" + "\n".join(f"# {line}".rstrip() for line in rst.splitlines()) + "\n")
        else:                                   # a code cell after a code cell: a block of its own
            split = previous == "code" and not text.lstrip().startswith("#")
            parts.append(("# %%\n" if split else "\n") + text + "\n")
        previous = kind
    path = Path(out_dir) / tutorial.name
    path.write_text("\n".join(parts), encoding="utf-8")
    return path


# -- figures: the PNG files a tutorial writes into $NAVMEM_OUT -----------------------

_SEEN: dict = {}


def png_scraper(block, block_vars, gallery_conf):
    """sphinx-gallery image scraper: the PNGs that the code block just wrote (or rewrote) into
    $NAVMEM_OUT, shown under the block. The tutorials save their figures and close them, so the
    matplotlib scraper alone would find none."""
    out = Path(os.environ["NAVMEM_OUT"])
    new = []
    for path in sorted(out.glob("*.png"), key=lambda p: p.stat().st_mtime_ns):
        stamp = path.stat().st_mtime_ns
        if _SEEN.get(path) != stamp:
            _SEEN[path] = stamp
            new.append(path)
    rst = []
    for path in new:
        target = Path(next(block_vars["image_path_iterator"]))
        shutil.copyfile(path, target)
        # a plain image at its own size, which Sphinx links to the file itself (html_scaled_image_link):
        # the page shrinks a wide figure to the column, a click opens it full size
        where = target.relative_to(Path(gallery_conf["src_dir"])).as_posix()
        rst += ["", f".. image:: /{where}", f"   :alt: {path.stem}", "   :scale: 100", "   :class: navmem-figure", ""]
    return "\n".join(rst) + "\n" if rst else ""


# -- the API reference: navmem.py by its sections, the lab by its modules ----------------

def api_pages(root: Path, out_dir: Path) -> None:
    """Write api/navmem.rst (every public name of navmem.py under the section of the paper it stands
    in, in the order of the file) and api/lab.rst (each lab module's own names)."""
    import navmem
    source = (root / "navmem.py").read_text(encoding="utf-8").splitlines()
    headers = [(k, m.group(1), m.group(2)) for k, line in enumerate(source)
               if (m := re.match(r"^# (\d)\. (.+)$", line))]
    where = {}
    for k, line in enumerate(source):
        m = re.match(r"^(?:class|def) (\w+)|^(\w+)\s*(?::[^=]*)?=", line)
        if m and (m.group(1) or m.group(2)) not in where:
            where[m.group(1) or m.group(2)] = k
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = ["navmem.py: the paper's system", "==============================", "",
             ".. automodule:: navmem", "   :no-members:", ""]
    for n, (start, number, title) in enumerate(headers):
        end = headers[n + 1][0] if n + 1 < len(headers) else len(source)
        names = sorted((where[name], name) for name in navmem.__all__ if start <= where.get(name, -1) < end)
        heading = f"{number}. {title}"
        lines += [heading, "-" * len(heading), ""]
        for _, name in names:
            obj = getattr(navmem, name)
            if isinstance(obj, type):
                lines += [f".. autoclass:: navmem.{name}", "   :members:", ""]
            elif callable(obj):
                lines += [f".. autofunction:: navmem.{name}", ""]
            else:
                lines += [f".. autodata:: navmem.{name}", "   :no-value:", ""]
    (out_dir / "navmem.rst").write_text("\n".join(lines), encoding="utf-8")
    modules = sorted(p.stem for p in (root / "navmem_lab").glob("*.py") if not p.stem.startswith("_"))
    lab = ["navmem_lab: the lab", "===================", "", ".. automodule:: navmem_lab", "   :no-members:", ""]
    for module in modules:
        title = f"navmem_lab.{module}"
        lab += [title, "-" * len(title), "", f".. automodule:: navmem_lab.{module}", "   :members:", ""]
    (out_dir / "lab.rst").write_text("\n".join(lab), encoding="utf-8")


def literal_if_not_rst(app, what, name, obj, options, lines) -> None:
    """autodoc-process-docstring: a docstring that is not clean reStructuredText (navmem's are
    written to be read in a terminal) is shown as it is, in a literal block, rather than warned about."""
    if not any(line.strip() for line in lines):
        return
    from docutils.core import publish_doctree
    stream = io.StringIO()
    try:
        publish_doctree("\n".join(lines), settings_overrides={"report_level": 2, "halt_level": 5,
                                                              "warning_stream": stream, "env": app.env})
        clean = not stream.getvalue()
    except Exception:                     # a directive or role that needs more of Sphinx than this: play safe
        clean = False
    if not clean:
        lines[:] = ["::", ""] + ["    " + line for line in lines] + [""]


# -- figures quoted in the guide, against the saved runs they come from ------------------
#
# A passage of a guide page that quotes a saved run opens with a comment naming the file (under
# docs/) and the command that makes it, and closes with another:
#
#     .. saved-run: learning/report.md; made by: navmem curves ... -o docs/learning --report-only
#     ... every decimal and percentage quoted here is in docs/learning/report.md ...
#     .. end-saved-run
#
# tests/test_docs.py fails when a figure of such a passage is not in the file it names. When a run
# is made again, `python docs/navmem_docs.py saved-runs` lists each passage's command and the
# figures that no longer match (`--run` runs the commands first), for the page to be brought up to date.

_SAVED = re.compile(r"^\.\. saved-run: (\S+); made by: (.+?)\n(.*?)^\.\. end-saved-run$", re.M | re.S)
_FIGURE = re.compile(r"[+−-]?\d+\.\d+%?|\d+(?:\.\d+)?%")


def saved_run_passages(text: str) -> list:
    """[(file under docs/, command, passage)] of a page's marked passages."""
    return [(m.group(1), m.group(2).strip(), m.group(3)) for m in _SAVED.finditer(text)]


def quoted_figures(passage: str) -> list:
    """The figures a passage quotes: decimals (0.91, +0.107, −0.035) and percentages (94%), as written."""
    return _FIGURE.findall(passage)


def _plain(figure: str) -> str:
    return figure.replace("−", "-").lstrip("+").rstrip("%")


def stale_figures(page: Path, docs: Path) -> list:
    """[(saved file, figure)] of the figures of a page's marked passages that its saved run does not hold
    (a missing file is reported with figure None)."""
    out = []
    for name, _, passage in saved_run_passages(page.read_text(encoding="utf-8")):
        path = docs / name
        if not path.is_file():
            out.append((name, None))
            continue
        saved = path.read_text(encoding="utf-8").replace("−", "-")
        held = set(re.findall(r"-?\d+(?:\.\d+)?", saved))
        out += [(name, f) for f in quoted_figures(passage) if _plain(f) not in held]
    return out


def _saved_runs_main(argv) -> int:
    import subprocess
    docs = Path(__file__).resolve().parent
    pages = sorted((docs / "guide").glob("*.rst"))
    if "--run" in argv:
        commands = dict.fromkeys(c for p in pages for _, c, _ in saved_run_passages(p.read_text(encoding="utf-8")))
        for command in commands:
            print("running:", command, flush=True)
            subprocess.run(command, shell=True, check=True, cwd=docs.parent)
    bad = 0
    for page in pages:
        for name, command, passage in saved_run_passages(page.read_text(encoding="utf-8")):
            stale = [f for n, f in stale_figures(page, docs) if n == name]
            bad += len(stale)
            print(f"{page.name}: {len(quoted_figures(passage))} figures from docs/{name} ({command})"
                  + (f"; not in it: {', '.join(map(str, stale))}" if stale else ": all match"))
    return 1 if bad else 0


if __name__ == "__main__":
    import sys
    if sys.argv[1:2] != ["saved-runs"]:
        raise SystemExit("usage: python docs/navmem_docs.py saved-runs [--run]")
    raise SystemExit(_saved_runs_main(sys.argv[2:]))
