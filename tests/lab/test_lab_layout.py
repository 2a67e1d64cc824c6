"""The lab's modules talk to each other through public names only.

A name with a leading underscore is a module's own business: another lab module that imports it, or
reaches it as ``navmem_lab.x._y``, ties itself to code its owner may change at will. The check reads
every module of navmem_lab/ with ast (imports inside functions too) and names module and name.
"""
import ast
from pathlib import Path

import pytest

import navmem_lab

LAB = Path(navmem_lab.__file__).resolve().parent
MODULES = sorted(p.stem for p in LAB.glob("*.py"))


def _private(name: str) -> bool:
    """A leading underscore, but not a dunder such as __version__ or __file__."""
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _dotted(node) -> str | None:
    """``a.b.c`` for an attribute chain on a plain name, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return ".".join([node.id, *reversed(parts)])


def private_lab_uses(source: str, module: str, package: str = "navmem_lab") -> list:
    """(line, 'owner._name') for every private name of another module of ``package`` that the code
    of ``package``.``module`` imports (``from navmem_lab.x import _y``, anywhere in the file, also
    relatively: ``from .x import _y``) or reaches as an attribute (``navmem_lab.x._y``, also
    through ``import navmem_lab.x as x`` or ``from navmem_lab import x``)."""
    tree = ast.parse(source)
    own = package if module == "__init__" else f"{package}.{module}"
    aliases = {}                              # local name -> the module of the package it stands for
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name == package or a.name.startswith(package + "."):
                    aliases[a.asname or package] = a.name if a.asname else package
        elif isinstance(node, ast.ImportFrom):
            if node.level:                    # relative: from .x import _y, from . import x
                owner = ".".join(filter(None, [package, node.module]))
            elif node.module == package or (node.module or "").startswith(package + "."):
                owner = node.module
            else:
                continue
            for a in node.names:
                if _private(a.name) and owner != own:
                    found.append((node.lineno, f"{owner}.{a.name}"))
                elif owner == package:        # from navmem_lab import sweeps: sweeps._y below
                    aliases[a.asname or a.name] = f"{package}.{a.name}"
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Attribute) and _private(node.attr)):
            continue
        base = _dotted(node.value)
        if base is None:
            continue
        head, _, rest = base.partition(".")
        if head not in aliases:
            continue
        owner = ".".join(filter(None, [aliases[head], rest]))
        if owner != own:
            found.append((node.lineno, f"{owner}.{node.attr}"))
    return sorted(found)


@pytest.mark.parametrize("module", MODULES)
def test_no_lab_module_uses_a_private_name_of_another(module):
    uses = private_lab_uses((LAB / f"{module}.py").read_text(encoding="utf-8"), module)
    assert uses == [], "navmem_lab." + module + " uses private names of other lab modules: " + ", ".join(
        f"{name} (line {line})" for line, name in uses) + "; make them public (documented) or move them"


def test_the_check_finds_every_way_of_reaching_a_private_name():
    source = '''
from navmem_lab.sweeps import _row_key, sweep
from navmem_lab.plots import (
    plot_view,
    _close_figures,
)
import navmem_lab.demos as demos
import navmem_lab.curves
from navmem_lab import manual
from . import progress
from .stats import _helper


def f():
    from navmem_lab.localisation import _figures_inputs
    return demos._frame, navmem_lab.curves._short, manual._backend(), progress._Bar
'''
    assert private_lab_uses(source, "cli") == [
        (2, "navmem_lab.sweeps._row_key"), (3, "navmem_lab.plots._close_figures"), (11, "navmem_lab.stats._helper"),
        (15, "navmem_lab.localisation._figures_inputs"), (16, "navmem_lab.curves._short"),
        (16, "navmem_lab.demos._frame"), (16, "navmem_lab.manual._backend"), (16, "navmem_lab.progress._Bar")]


def test_the_check_leaves_public_names_dunders_own_names_and_navmem_alone():
    source = '''
from navmem import _check_range, load_map
import navmem
from navmem_lab.sweeps import sweep, SweepSpec
from navmem_lab.cli import _Parser
import navmem_lab
from navmem_lab import sweeps


def g(x):
    return navmem._atomic_write, navmem_lab.__file__, sweeps.__doc__, sweeps.sweep, x._private, _Parser
'''
    assert private_lab_uses(source, "cli") == []          # its own _Parser; navmem's names are another check's
    assert private_lab_uses(source, "plots") == [(5, "navmem_lab.cli._Parser")]


# -- navmem.py's private names: none in the lab ---------------------------------------

# Underscored names that are public protocols, not private: namedtuple's API, IPython's display hook and
# os._exit (the documented exit without clean-up, for a process whose parent is gone).
PROTOCOLS = {"_fields", "_replace", "_asdict", "_make", "_repr_png_", "_exit"}


def private_navmem_uses(source: str) -> list:
    """(line, name) for every private name the code takes from navmem.py: ``from navmem import _x``
    (anywhere in the file) or ``navmem._x`` (also through ``import navmem as n``)."""
    tree = ast.parse(source)
    names = {a.asname or a.name for node in ast.walk(tree) if isinstance(node, ast.Import)
             for a in node.names if a.name == "navmem"}
    found = [(node.lineno, a.name) for node in ast.walk(tree)
             if isinstance(node, ast.ImportFrom) and node.module == "navmem" and not node.level
             for a in node.names if _private(a.name)]
    found += [(node.lineno, node.attr) for node in ast.walk(tree) if isinstance(node, ast.Attribute)
              and isinstance(node.value, ast.Name) and node.value.id in names and _private(node.attr)]
    return sorted(found)


def private_attribute_uses(source: str) -> list:
    """(line, 'x._y') for every private attribute the code reads of an object that is not its own
    (``self`` or ``cls``): ``pim._prepare``, ``world._cell``; protocols (PROTOCOLS) aside."""
    return sorted((node.lineno, f"{ast.unparse(node.value)}.{node.attr}") for node in ast.walk(ast.parse(source))
                  if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in PROTOCOLS
                  and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")))


@pytest.mark.parametrize("module", MODULES)
def test_no_lab_module_uses_a_private_name_of_navmem(module):
    source = (LAB / f"{module}.py").read_text(encoding="utf-8")
    uses = private_navmem_uses(source) + private_attribute_uses(source)
    assert uses == [], f"navmem_lab.{module} uses private names of navmem.py: " + ", ".join(
        f"{name} (line {line})" for line, name in uses) + "; make them public (documented) or move them"


def test_the_navmem_check_finds_private_names_however_they_are_reached():
    source = '''
import navmem
import navmem as nm
from navmem import World, _atomic_write
from navmem import (
    load_map,
    _grey,
)


def f(pim, world, row):
    return navmem._check_range, nm._wrap, pim._prepare(1), world._cell, self._own, row._fields, navmem.World
'''
    assert private_navmem_uses(source) == [(4, "_atomic_write"), (5, "_grey"), (12, "_check_range"), (12, "_wrap")]
    assert private_attribute_uses(source) == [(12, "navmem._check_range"), (12, "nm._wrap"), (12, "pim._prepare"),
                                              (12, "world._cell")]
