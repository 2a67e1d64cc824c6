"""Every public constant of navmem and navmem_lab says in one line what it means, where autodoc
reads it: a ``#:`` comment on the line(s) just above its assignment or at the end of its last line,
or a string just below it (an attribute docstring). Without one, the API page shows the docstring
of its type ("dict() -> new empty dictionary")."""
import ast
import functools
import importlib.util
import io
import tokenize
import types
from pathlib import Path

import pytest

import navmem
import navmem_lab

ROOT = Path(navmem.__file__).resolve().parent
LAB_FILES = sorted(p for p in (ROOT / "navmem_lab").glob("*.py") if not p.name.startswith("_"))


def _is_constant(obj) -> bool:
    return not (isinstance(obj, (type, types.ModuleType)) or callable(obj))


@functools.cache
def constant_docs(path: Path) -> dict:
    """{name: its one-line meaning or None} for every top-level assignment to a public name of a file
    (read once a file: each constant's test asks it again; do not change what it returns)."""
    source = path.read_text(encoding="utf-8")
    lines = source.splitlines()
    trailing = {}                                   # line number -> the #: comment ending it
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT and token.string.startswith("#:"):
            trailing[token.start[0]] = token.string[2:].strip()
    body = ast.parse(source).body
    docs = {}
    for k, node in enumerate(body):
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            name = node.target.id
        else:
            continue
        if name.startswith("_") or name in docs:
            continue
        doc = None
        after = body[k + 1] if k + 1 < len(body) else None
        if (isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            doc = after.value.value.strip()
        elif node.end_lineno in trailing and lines[node.end_lineno - 1].lstrip()[:2] != "#:":
            doc = trailing[node.end_lineno]
        elif lines[node.lineno - 2].lstrip().startswith("#:"):
            doc = lines[node.lineno - 2].lstrip()[2:].strip()
        docs[name] = doc or None
    return docs


def _public_constants():
    """(module file, name) of every public constant of navmem.__all__ and navmem_lab.__all__, by where it is defined."""
    out = [("navmem.py", n) for n in navmem.__all__ if _is_constant(getattr(navmem, n))]
    lab = {p.name: constant_docs(p) for p in LAB_FILES}
    for name in navmem_lab.__all__:
        if name in ("__version__",) or not _is_constant(getattr(navmem_lab, name, None)):
            continue
        homes = [f for f, docs in lab.items() if name in docs]
        out.append((f"navmem_lab/{homes[0]}" if homes else "navmem_lab (defined nowhere)", name))
    return out


CONSTANTS = _public_constants()


def test_there_are_constants_to_check():
    assert len(CONSTANTS) >= 60, CONSTANTS


@pytest.mark.parametrize("where,name", CONSTANTS, ids=[n for _, n in CONSTANTS])
def test_every_public_constant_has_a_one_line_meaning(where, name):
    path = ROOT / where
    assert path.is_file(), f"{name} is public but no module of the lab assigns it"
    doc = constant_docs(path).get(name)
    assert doc, (f"{where}: {name} has no meaning autodoc can read: add a '#:' comment above it or at the "
                 "end of its assignment, or a docstring just below it")
    assert len(doc.splitlines()[0]) >= 12, f"{name}: {doc!r} is too short to say what it means"


def test_the_checker_finds_each_kind_of_meaning_and_misses_a_plain_comment(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("#: above it, one line\nA = 1\nB = {\n  1: 2,\n}  #: at the end of its last line\n"
                    "C = (1,\n     2)\n\"\"\"below it, a docstring\"\"\"\n# a plain comment\nD = 4\nE = 5  # plain\n"
                    "F = {  #: on the first line of three\n  1: 2,\n}\n_G = 7  #: private\n")
    assert constant_docs(path) == {"A": "above it, one line", "B": "at the end of its last line",
                                   "C": "below it, a docstring", "D": None, "E": None, "F": None}


@pytest.mark.skipif(not importlib.util.find_spec("sphinx"), reason="Sphinx (the docs extra) is not installed")
def test_autodoc_reads_the_same_meanings():
    """Sphinx's own reader of module source (what autodoc shows) finds a meaning for each constant too."""
    from sphinx.pycode import ModuleAnalyzer
    by_module = {}
    for where, name in CONSTANTS:
        module = where[:-3].replace("/", ".")
        if module not in by_module:
            analyzer = ModuleAnalyzer.for_file(str(ROOT / where), module)
            by_module[module] = {key[1] for key in analyzer.find_attr_docs()}
        assert name in by_module[module], f"autodoc finds no meaning for {module}.{name}"
