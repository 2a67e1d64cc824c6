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
    ("Map", "top_view"): "Map's notebook picture is drawn by 9. Pictures",
    ("World", "top_view"): "World's notebook picture is drawn by 9. Pictures",
    ("World", "StereoCameras"): "the world carries the cameras of 3. Stereo cameras",
    ("LVQNetwork", "fit_lvq_networks"): "LVQNetwork.fit and fit_lvq_networks build each other",
    ("fit_lvq_networks", "RegionSettings"): "its default settings are the Region Classifier's",
    ("make_view_data", "ViewSettings"): "its default rows are the View Classifier's",
    ("make_entry_views", "ViewSettings"): "its default rows are the View Classifier's",
    ("make_views_at", "ViewSettings"): "its default rows are the View Classifier's",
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


def test_navmem_reaches_the_lab_only_inside_notebook_pictures_and_its_main():
    """No import of navmem_lab at module level; inside a function only where a repr draws a figure."""
    places = []
    for node in ast.walk(CORE):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            if any(n.split(".")[0] == "navmem_lab" for n in names):
                places.append(node.lineno)
    owners = {}
    for node in ast.walk(CORE):
        if isinstance(node, (ast.FunctionDef, ast.If)):
            for sub in ast.walk(node):
                if getattr(sub, "lineno", None) in places:
                    owners.setdefault(sub.lineno, node)
    for line in places:
        owner = owners.get(line)
        ok = (isinstance(owner, ast.FunctionDef) and owner.name == "_repr_png_") or (
            isinstance(owner, ast.If) and "__main__" in ast.unparse(owner.test))
        assert ok, f"navmem.py line {line} imports navmem_lab outside a _repr_png_ or the __main__ guard"
    assert places, "the reprs of ProcessingImageModule and BehaviourLearner draw with navmem_lab.plots"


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
    assert headers == ["1. Map", "2. World and robot", "3. Stereo cameras", "4. Processing Image Module",
                       "5. Learning core", "6. Memory", "7. Behaviours", "8. Coordinator", "9. Pictures"]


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
