"""Test set-up: a non-interactive plotting backend (set here, never in the library), and grading.

Grading a student's file: ``python -m pytest ... --impl student_rules.py``. Every function or
class the file defines under a name of navmem's public API (``q_update``, ``lvq2_update``, ...)
replaces navmem's own for the whole run, inside navmem too: navmem's Dyna planning then calls the
student's ``q_update``, and ``KohonenVQ.fit`` the student's ``vq_update``. Without ``--impl`` the
tests run against navmem's own functions. tests/assignments.py lists which tests grade which
function (the guide's "For instructors" page, docs/guide/instructors.rst, prints them).

Property tests (hypothesis) draw the same examples on every run; set HYPOTHESIS_PROFILE=explore
for fresh random ones.

With pytest-xdist installed (the test extra has it), ``python -m pytest`` runs the tests over the
machine's cores (up to 4 worker processes); ``-n 0`` runs them all in this one, ``-n N`` on N.
The tests pass either way: none depends on another's order or process.

The fixtures at the end are the models that tests in more than one file need (tests/ and
tests/lab/ alike: this conftest covers both); plain helpers are in tests/helpers.py.
"""
import importlib.util
import inspect
import os
import runpy
from pathlib import Path

import pytest
from helpers import SMALL_PIM, TINY_PIM

import navmem
import navmem_lab

os.environ.setdefault("MPLBACKEND", "Agg")

# Hypothesis and its profiles come with the property tests' files (tests/properties.py): a grading run
# (--impl), which collects none of them, leaves it unimported, a second saved in each of the many runs
# test_grading starts.


def pytest_addoption(parser):
    parser.addoption(
        "--impl", metavar="FILE.py", default=None,
        help="grade a student's module: the functions it defines with the names of navmem's "
             "(q_update, lvq2_update, ...) replace navmem's own for this run. "
             "Example: python -m pytest tests/test_learning.py -k smdp --impl student_rules.py")


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """Spread the tests over the cores (pytest-xdist) unless told how (-n, -p no:xdist, --pdb), and not
    for a grading run (--impl: a few selected tests, which the suite itself starts in child processes)."""
    if not config.pluginmanager.hasplugin("xdist") or os.environ.get("PYTEST_XDIST_WORKER") \
            or config.getoption("numprocesses", None) is not None or config.getoption("usepdb", False) \
            or config.getoption("collectonly", False) or config.getoption("impl", None):
        return
    cores = min(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1, 4)
    if cores > 1:
        config.option.numprocesses, config.option.dist, config.option.tx = cores, "worksteal", ["popen"] * cores


def _student_module(path: Path):
    """Import a student's file under a name of its own (it is not on sys.path)."""
    if not path.is_file():
        raise pytest.UsageError(f"--impl {path}: no such file")
    spec = importlib.util.spec_from_file_location(f"navmem_student_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as err:             # a student's file may raise anything, a SyntaxError too
        raise pytest.UsageError(f"--impl {path}: cannot be imported: {type(err).__name__}: {err}") from None
    return module


def _replacements(path: Path, navmem) -> dict:
    """name -> the student's object, for each public navmem name the file itself defines.

    Names the file only imports (numpy, navmem's own functions) are left alone; a function whose
    parameters are not named as navmem's is refused, since the tests pass some by name.
    """
    module = _student_module(path)
    found = {name: obj for name, obj in vars(module).items()
             if name in navmem.__all__ and getattr(obj, "__module__", None) == module.__name__}
    if not found:
        names = runpy.run_path(str(Path(__file__).with_name("assignments.py")))["ASSIGNMENTS"]
        raise pytest.UsageError(
            f"--impl {path}: defines none of navmem's functions; the assignments are "
            + ", ".join(names) + " (any name in navmem.__all__ may be replaced)")
    for name, obj in found.items():
        if inspect.isfunction(obj):
            want = list(inspect.signature(getattr(navmem, name)).parameters)
            got = list(inspect.signature(obj).parameters)
            if got != want:
                raise pytest.UsageError(f"--impl {path}: {name}({', '.join(got)}) must take the parameters of "
                                        f"navmem's: {name}({', '.join(want)})")
    return found


def pytest_configure(config):
    given = config.getoption("impl")
    if not given:
        return
    import navmem
    path = (Path(config.invocation_params.dir) / given).resolve()
    found = _replacements(path, navmem)
    config._navmem_impl = (path, {name: getattr(navmem, name) for name in found})
    for name, obj in found.items():
        setattr(navmem, name, obj)


def pytest_unconfigure(config):
    impl = getattr(config, "_navmem_impl", None)
    if impl:
        import navmem
        for name, obj in impl[1].items():
            setattr(navmem, name, obj)


def pytest_report_header(config):
    impl = getattr(config, "_navmem_impl", None)
    if impl:
        return f"navmem --impl: {', '.join(sorted(impl[1]))} from {impl[0]}"
    return None


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    """Say at the end, even with -q, whose functions were graded."""
    impl = getattr(config, "_navmem_impl", None)
    if impl:
        terminalreporter.write_line(f"graded with --impl: {', '.join(sorted(impl[1]))} from {impl[0]}")


# -- models that tests in more than one file share -----------------------------------
# Trained once a session, as the tests only read them; ``learner`` is taught on by the tests that
# use it, so each module gets its own.

@pytest.fixture(scope="session")
def models(tmp_path_factory):
    """A learner file and a Processing Image Module file, and their loaders."""
    folder = tmp_path_factory.mktemp("models")
    learner = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 100, seed=1)
    pim = navmem_lab.train_pim("paper", seed=1, **TINY_PIM)
    return {"learner": (navmem_lab.save_learner(folder / "learner.npz", learner), navmem_lab.load_learner),
            "pim": (navmem_lab.save_pim(folder / "pim.npz", pim), navmem_lab.load_pim)}


@pytest.fixture(scope="session")
def pim():
    """A Processing Image Module of the paper's map, small (SMALL_PIM), seed 3."""
    return navmem_lab.train_pim("paper", seed=3, **SMALL_PIM)


@pytest.fixture(scope="session")
def pim_file(tmp_path_factory):
    """A Processing Image Module of the loop map, saved."""
    path = tmp_path_factory.mktemp("show") / "pim.npz"
    navmem_lab.save_pim(path, navmem_lab.train_pim("loop", seed=0, data=navmem_lab.PIMDataSettings(per_region=12)))
    return path


@pytest.fixture(scope="module")
def learner():
    """curve_turn_right on the loop map after 150 decisions, seed 3."""
    learner = navmem.BehaviourLearner("loop", navmem.BehaviourRegistry.discover()["curve_turn_right"], seed=3)
    learner.learn(150)
    return learner
