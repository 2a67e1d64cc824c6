"""The two layers: navmem.py is the paper's system, read top to bottom; navmem_lab stands beside it.

These tests read the source as a student would: what navmem.py imports, the order its names are
defined in, what ``__all__`` lists. The linter runs here too, so that CI fails on a lint error.
"""
import ast
import importlib
import importlib.util
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import navmem
import navmem_lab

ROOT = Path(navmem.__file__).resolve().parent
CORE = ast.parse((ROOT / "navmem.py").read_text(encoding="utf-8"))
LAB_MODULES = sorted(m.name for m in pkgutil.iter_modules(navmem_lab.__path__) if not m.name.startswith("_"))

# The forward references navmem.py keeps, each from a method or function body, with its reason.
ALLOWED_FORWARD = {
    ("World", "StereoCameras"): "the world carries the cameras of 3. Stereo cameras",
    ("LVQNetwork", "fit_lvq_networks"): "LVQNetwork.fit and fit_lvq_networks build each other",
    ("fit_lvq_networks", "RegionSettings"): "its default settings are the Region Classifier's",
}


def defined_names(node) -> list:
    if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
        return [node.name]
    if isinstance(node, ast.Assign):
        return [t.id for t in node.targets if isinstance(t, ast.Name)]
    if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
        return [node.target.id]
    return []


def used_names(node) -> set:
    """Names a top-level statement reads, leaving out annotations (strings at run time here)."""
    skip = set()
    for sub in ast.walk(node):
        annotations = []
        if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
            args = sub.args
            annotations = [a.annotation for a in args.posonlyargs + args.args + args.kwonlyargs
                           + [args.vararg, args.kwarg] if a is not None and a.annotation is not None]
            annotations += [sub.returns] if sub.returns is not None else []
        elif isinstance(sub, ast.AnnAssign):
            annotations = [sub.annotation]
        for a in annotations:
            skip.update(id(x) for x in ast.walk(a))
    return {sub.id for sub in ast.walk(node) if isinstance(sub, ast.Name) and id(sub) not in skip}


def forward_references(tree) -> list:
    """(user, name) for every top-level name read by a statement that stands before its definition."""
    where = {}
    for k, node in enumerate(tree.body):
        for name in defined_names(node):
            where.setdefault(name, k)
    out = []
    for k, node in enumerate(tree.body):
        names = defined_names(node)
        for name in sorted(used_names(node)):
            if where.get(name, -1) > k and name not in names:
                out.append((names[0] if names else f"line {node.lineno}", name))
    return out


def test_importing_navmem_imports_neither_the_lab_nor_matplotlib():
    code = "import sys, navmem; print(sorted(m for m in ('navmem_lab', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"


def test_navmem_py_never_names_the_lab():
    """Not in an import, a lazy import, a string, a comment or a __main__ guard: the core knows
    nothing of what is built on it (the lab adds navmem's notebook pictures when it is imported)."""
    text = (ROOT / "navmem.py").read_text(encoding="utf-8")
    lines = [k for k, line in enumerate(text.splitlines(), 1) if "navmem_lab" in line.replace("-", "_")]
    assert lines == [], f"navmem.py names navmem_lab on lines {lines}"
    assert "__main__" not in text, "navmem.py has a __main__ guard: the command line is navmem_lab's"


# Lines of each part of navmem.py (the preamble is everything before "0. Errors and checks": the
# docstring, the imports and __all__), so that the file cannot grow again unnoticed: a part that
# must grow says so here, in a change someone reviews. The budgets leave each part a few lines;
# the whole file is held to MAX_LINES besides, so that one part grows only where another shrinks.
SECTION_BUDGETS = {"preamble": 100, "0. Errors and checks": 100, "1. Map": 660, "2. World and robot": 350,
                   "3. Stereo cameras": 390, "4. Processing Image Module": 745, "5. Learning core": 235,
                   "6. Memory": 265, "7. Behaviours": 280, "8. Coordinator": 1055}
# 4,000 until issue 22 gave the upper level what it needs without a compass: the belief as one object
# (PlaceBelief: its moves by relative exit, reorient, the region it stops on), the odometry, the exit it
# read from it and the arrival it decides itself, +100 lines net (Memory +70, Coordinator +10, Map +15 for
# the relative sides, which moved there).
# 4,100 until issue 23 made learning quicker, to the same bits: a few rays (the ground truth's three a
# decision) cast one at a time in plain Python (+30 lines, Stereo cameras), the band medians in two calls
# (+4), and a learner's count of the decisions it was asked for (+2, Behaviours).
MAX_LINES = 4140


def section_lengths(text: str) -> dict:
    """Lines of every section of navmem.py's text, each from the '# ====' rule above its '# N. Title'
    header to the rule above the next (the preamble: everything before the first)."""
    lines = text.splitlines()
    starts = [(k - 1, line[2:].split(":")[0]) for k, line in enumerate(lines)
              if line[:2] == "# " and line[2:3].isdigit() and ". " in line[:6]]
    if not starts:
        return {"preamble": len(lines)}
    out = {"preamble": starts[0][0]}
    for (start, name), (end, _) in zip(starts, [*starts[1:], (len(lines), None)]):
        out[name] = end - start
    return out


def over_budget(lengths: dict, budgets: dict) -> list:
    """'section N: L lines, K over its budget of B' for every section over budget (or with none)."""
    return [f"section {name}: {n} lines, {n - budgets[name]} over its budget of {budgets[name]}"
            if name in budgets else f"section {name}: {n} lines and no budget in SECTION_BUDGETS"
            for name, n in lengths.items() if n > budgets.get(name, -1)]


def test_every_section_of_navmem_py_keeps_to_its_line_budget():
    lengths = section_lengths((ROOT / "navmem.py").read_text(encoding="utf-8"))
    assert set(lengths) == set(SECTION_BUDGETS), sorted(lengths)
    assert over_budget(lengths, SECTION_BUDGETS) == []


def test_navmem_py_is_at_most_max_lines_long():
    n = len((ROOT / "navmem.py").read_text(encoding="utf-8").splitlines())
    assert n <= MAX_LINES, f"navmem.py is {n} lines, {n - MAX_LINES} over its {MAX_LINES}"


def test_the_budget_check_says_which_section_is_over_and_by_how_much():
    rule = "# " + "=" * 20
    text = "\n".join(['"""doc"""', "import math", rule, "# 1. Map", rule, *["x = 1"] * 9, rule, "# 2. World: w",
                      rule, "y = 2"])
    lengths = section_lengths(text)
    assert lengths == {"preamble": 2, "1. Map": 12, "2. World": 4}
    assert over_budget(lengths, {"preamble": 2, "1. Map": 10, "2. World": 4}) == [
        "section 1. Map: 12 lines, 2 over its budget of 10"]
    assert over_budget(lengths, {"preamble": 2, "1. Map": 12}) == [
        "section 2. World: 4 lines and no budget in SECTION_BUDGETS"]


def test_all_lists_every_public_name_of_navmem_py_in_the_order_of_the_file():
    public = [n for node in CORE.body for n in defined_names(node) if not n.startswith("_")]
    assert navmem.__all__ == public
    assert all(hasattr(navmem, name) for name in navmem.__all__)


def test_every_helper_stands_before_its_first_use():
    forward = forward_references(CORE)
    private = [(user, name) for user, name in forward if name.startswith("_")]
    assert private == [], f"helpers used before they are defined: {private}"
    unexplained = [pair for pair in forward if pair not in ALLOWED_FORWARD]
    assert unexplained == [], f"used before they are defined: {unexplained}"
    assert set(ALLOWED_FORWARD) <= set(forward), "an allowed forward reference is gone: drop it from the list"


def test_the_order_check_finds_a_helper_used_too_early():
    tree = ast.parse("def f():\n    return _g()\n\n\ndef _g():\n    return 1\n\n\nX = h(1)\n\n\ndef h(x):\n    return x\n")
    assert forward_references(tree) == [("f", "_g"), ("X", "h")]


def test_navmem_py_reads_in_the_order_of_the_data_flow():
    text = (ROOT / "navmem.py").read_text(encoding="utf-8")
    headers = [line[2:].split(":")[0] for line in text.splitlines() if line[:2] == "# " and line[2:3].isdigit()
               and ". " in line[:6]]
    assert headers == ["0. Errors and checks", "1. Map", "2. World and robot", "3. Stereo cameras", "4. Processing Image Module",
                       "5. Learning core", "6. Memory", "7. Behaviours", "8. Coordinator"]


@pytest.mark.parametrize("name", LAB_MODULES)
def test_every_lab_module_says_what_it_is_for_and_what_it_uses(name):
    module = importlib.import_module(f"navmem_lab.{name}")
    doc = module.__doc__ or ""
    assert doc.startswith(f"navmem_lab.{name}: ") and "Uses from navmem.py" in doc, name


@pytest.mark.parametrize("name", [m for m in LAB_MODULES if m != "envs"])
def test_the_lab_namespace_holds_every_public_name_of_its_modules(name):
    module = importlib.import_module(f"navmem_lab.{name}")
    tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
    public = [n for node in tree.body for n in defined_names(node) if not n.startswith("_")]
    missing = [n for n in public if n not in navmem_lab.__all__ or getattr(navmem_lab, n) is not getattr(module, n)]
    assert missing == []


def test_the_gym_names_come_on_first_use():
    pytest.importorskip("gymnasium")
    from navmem_lab import envs
    assert navmem_lab.NavMemEnv is envs.NavMemEnv and {"NavMemEnv", "register_envs", "gym_env_id"} <= set(
        navmem_lab.__all__)


def test_no_lab_module_shares_its_name_with_a_lab_function():
    """navmem_lab.bench would be the function, not the module: one name, one thing."""
    assert not set(LAB_MODULES) & set(navmem_lab.__all__)


def test_the_linter_passes():
    """ruff, configured in pyproject.toml, finds nothing (it is in the test extra: pip install '.[test]')."""
    assert importlib.util.find_spec("ruff"), "ruff is missing: pip install '.[test]'"
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."], capture_output=True,
                         text=True, cwd=ROOT)
    assert out.returncode == 0, f"ruff found:\n{out.stdout}{out.stderr}"


def guide_modules(text: str) -> list:
    """The modules the layout guide's table of the lab lists: its rows' first cells, ``name``."""
    table = text[text.index("   * - module of ``navmem_lab``"):]
    table = table[:table.index("\n\n", table.index("   * - ``"))]
    return [line.split("``")[1] for line in table.splitlines() if line.startswith("   * - ``")]


def test_the_layout_guide_lists_every_lab_module_once_with_its_job():
    text = (ROOT / "docs" / "guide" / "layout.rst").read_text(encoding="utf-8")
    listed = guide_modules(text)
    assert sorted(listed) == LAB_MODULES, f"in the guide, not a module: {sorted(set(listed) - set(LAB_MODULES))}; " \
                                          f"a module the guide misses: {sorted(set(LAB_MODULES) - set(listed))}"
    assert len(listed) == len(set(listed))
    assert guide_modules("   * - module of ``navmem_lab``\n     - job\n   * - ``a``\n     - x\n   * - ``b``\n"
                         "     - y\n\nafter\n   * - ``c``\n") == ["a", "b"]
