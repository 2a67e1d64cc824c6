"""Grading a student's rule: each assignment's test selection passes on a right file and fails on
a wrong one, and a file that cannot be graded says why (``--impl``, see conftest.py)."""
import importlib
import pkgutil
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from assignments import ASSIGNMENTS, SHEETS, command, pytest_args, sheet_command

import navmem
import navmem_lab

ROOT = Path(navmem.__file__).resolve().parent

# A student who got every rule right, written afresh (not copied from navmem.py).
RIGHT = '''
import math
import numpy as np


def in_window(d_i, d_j, w):
    near, far = sorted((d_i, d_j))
    return far == 0 or near / far > (1 - w) / (1 + w)


def lvq2_update(m, labels, x, y, alpha, window=0.3):
    m = np.array(m, dtype=float)
    d = np.linalg.norm(m - x, axis=1)
    first, second = np.argsort(d, kind="stable")[:2]
    if labels[first] != y and labels[second] == y and in_window(d[first], d[second], window):
        m[first] = m[first] - alpha * (x - m[first])
        m[second] = m[second] + alpha * (x - m[second])
    return m


def vq_update(m, counts, x):
    m, counts = np.array(m, dtype=float), np.array(counts, dtype=np.int64)
    c = int(np.argmin(np.linalg.norm(m - x, axis=1)))
    counts[c] += 1
    m[c] = m[c] + (x - m[c]) / counts[c]
    return m, counts


def q_update(q, s, a, reward, s_next, alpha, gamma, terminal=False):
    target = reward if terminal else reward + gamma * np.max(q[s_next])
    return float(q[s][a] + alpha * (target - q[s][a]))


def dyna_q_step(q, model, s, a, reward, s_next, terminal, settings, rng, trace=None):
    q[s][a] = q_update(q, s, a, reward, s_next, settings.alpha, settings.gamma, terminal)
    if settings.planning_steps == 0:
        return []
    model.learn(s, a, reward, s_next, terminal)
    return model.plan(q, settings.planning_steps, settings.alpha, settings.gamma, rng)


def smdp_update(q, s, o, rewards, s_next, alpha, gamma, terminal=False):
    import navmem
    if not rewards:
        raise navmem.NavmemError("smdp_update needs the rewards of at least one step")
    k = len(rewards)
    target = sum(r * gamma ** i for i, r in enumerate(rewards))
    if not terminal:
        target += gamma ** k * np.max(q[s_next])
    return float(q[s][o] + alpha * (target - q[s][o]))


def turned_angle_class(angle, arcs):
    k = int((angle % (2 * math.pi)) * arcs / (2 * math.pi))
    return min(k, arcs - 1)


def belief_predict(belief, transition):
    import navmem
    after = np.asarray(transition, dtype=float).dot(np.asarray(belief, dtype=float))
    if not after.sum() > 0:
        raise navmem.NavmemError("no place the robot may be in could have made that move")
    return after / after.sum()


def belief_update(belief, likelihood):
    import navmem
    b, p = np.asarray(belief, dtype=float), np.asarray(likelihood, dtype=float)
    if b.shape != p.shape:
        raise navmem.NavmemError(f"{p.shape} likelihoods, {b.shape} places: one a place")
    weighted = [pi * bi for pi, bi in zip(p, b)]
    total = sum(weighted)
    if not total > 0:
        raise navmem.NavmemError("the percept has probability 0 in every place the robot may be in")
    return np.array(weighted) / total
'''

# Classic mistakes, one function each: every selection must catch them.
WRONG = {
    "lvq2_update": {
        "no window": '''
            import numpy as np
            def lvq2_update(m, labels, x, y, alpha, window=0.3):
                m = np.array(m, dtype=float)
                d = np.linalg.norm(m - x, axis=1)
                i, j = np.argsort(d, kind="stable")[:2]
                if labels[i] != y and labels[j] == y:
                    m[i] -= alpha * (x - m[i])
                    m[j] += alpha * (x - m[j])
                return m''',
        "signs swapped": '''
            import numpy as np
            import navmem
            def lvq2_update(m, labels, x, y, alpha, window=0.3):
                m = np.array(m, dtype=float)
                d = np.linalg.norm(m - x, axis=1)
                i, j = np.argsort(d, kind="stable")[:2]
                if labels[i] != y and labels[j] == y and navmem.in_window(d[i], d[j], window):
                    m[i] += alpha * (x - m[i])
                    m[j] -= alpha * (x - m[j])
                return m''',
        "squared distances in the window": '''
            def in_window(d_i, d_j, w):
                near, far = sorted((d_i ** 2, d_j ** 2))
                return far == 0 or near / far > (1 - w) / (1 + w)''',
    },
    "vq_update": {
        "a fixed rate": '''
            import numpy as np
            def vq_update(m, counts, x):
                m, counts = np.array(m, dtype=float), np.array(counts, dtype=np.int64)
                c = int(np.argmin(np.linalg.norm(m - x, axis=1)))
                counts[c] += 1
                m[c] += 0.5 * (x - m[c])
                return m, counts''',
    },
    "q_update": {
        "bootstraps past the end": '''
            import numpy as np
            def q_update(q, s, a, reward, s_next, alpha, gamma, terminal=False):
                return float(q[s][a] + alpha * (reward + gamma * np.max(q[s_next]) - q[s][a]))''',
        "stores instead of returning": '''
            import numpy as np
            def q_update(q, s, a, reward, s_next, alpha, gamma, terminal=False):
                target = reward if terminal else reward + gamma * np.max(q[s_next])
                q[s][a] += alpha * (target - q[s][a])
                return float(q[s][a])''',
    },
    "dyna_q_step": {
        "never plans": '''
            import navmem
            def dyna_q_step(q, model, s, a, reward, s_next, terminal, settings, rng, trace=None):
                q[s][a] = navmem.q_update(q, s, a, reward, s_next, settings.alpha, settings.gamma, terminal)
                model.learn(s, a, reward, s_next, terminal)
                return []''',
        "plans before it remembers": '''
            import navmem
            def dyna_q_step(q, model, s, a, reward, s_next, terminal, settings, rng, trace=None):
                q[s][a] = navmem.q_update(q, s, a, reward, s_next, settings.alpha, settings.gamma, terminal)
                touched = model.plan(q, settings.planning_steps, settings.alpha, settings.gamma, rng)
                model.learn(s, a, reward, s_next, terminal)
                return touched''',
    },
    "smdp_update": {
        "gamma instead of gamma^k": '''
            import numpy as np
            def smdp_update(q, s, o, rewards, s_next, alpha, gamma, terminal=False):
                ret = sum(gamma ** i * r for i, r in enumerate(rewards))
                target = ret if terminal else ret + gamma * np.max(q[s_next])
                return float(q[s][o] + alpha * (target - q[s][o]))''',
        "rewards not discounted": '''
            import numpy as np
            def smdp_update(q, s, o, rewards, s_next, alpha, gamma, terminal=False):
                k = len(rewards)
                target = sum(rewards) if terminal else sum(rewards) + gamma ** k * np.max(q[s_next])
                return float(q[s][o] + alpha * (target - q[s][o]))''',
    },
    "turned_angle_class": {
        "negative angles not wrapped": '''
            import math
            def turned_angle_class(angle, arcs):
                return min(max(int(angle / (2 * math.pi) * arcs), 0), arcs - 1)''',
        "rounds to the nearest arc": '''
            import math
            def turned_angle_class(angle, arcs):
                return round((angle % (2 * math.pi)) / (2 * math.pi) * arcs) % arcs''',
    },
    "belief_update": {
        "the transition read backwards": '''
            import numpy as np
            def belief_predict(belief, transition):
                after = np.asarray(transition, dtype=float).T @ np.asarray(belief, dtype=float)
                return after / after.sum()''',
        "no normalisation": '''
            import numpy as np
            def belief_update(belief, likelihood):
                return np.asarray(likelihood, dtype=float) * np.asarray(belief, dtype=float)''',
        "NaN instead of an error": '''
            import numpy as np
            def belief_update(belief, likelihood):
                out = np.asarray(likelihood, dtype=float) * np.asarray(belief, dtype=float)
                with np.errstate(invalid="ignore"):
                    return out / out.sum()''',
    },
}


# No cache written into the checkout; no hypothesis plugin (none of these tests use it, and it
# takes a second to import in every one of these runs).
QUIET = ["-p", "no:cacheprovider", "-p", "no:hypothesispytest", "-o", "addopts=", "-q"]


def grade(tmp_path, args, code):
    """Run pytest on navmem's tests with a student's file; (return code, output)."""
    student = tmp_path / "student_rules.py"
    student.write_text(textwrap.dedent(code))
    out = subprocess.run([sys.executable, "-m", "pytest", *args, "--impl", str(student), *QUIET],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    return out.returncode, out.stdout + out.stderr


def test_every_assignment_is_a_public_function_of_navmem_with_its_tests():
    for name, a in ASSIGNMENTS.items():
        for n in (name, *a["also"]):
            assert n in navmem.__all__, n
        assert all((ROOT / f).is_file() for f in a["files"]), name
    assert set(WRONG) == set(ASSIGNMENTS)


def test_every_graded_rule_is_navmems_to_replace_and_no_lab_module_keeps_its_own():
    """--impl replaces a rule by setattr on the navmem module, so a graded name must be one of navmem's
    public names, and the lab must look it up as ``navmem.NAME`` when it runs: a ``from navmem import
    q_update`` in a lab module binds navmem's own rule there, and a student's would never reach it."""
    names = [n for name, a in ASSIGNMENTS.items() for n in (name, *a["also"])]
    assert [n for n in names if n not in navmem.__all__] == []
    modules = [navmem_lab]
    for found in pkgutil.iter_modules(navmem_lab.__path__):
        if found.name == "__main__":                      # importing it runs the command line
            continue
        try:
            modules.append(importlib.import_module(f"navmem_lab.{found.name}"))
        except ModuleNotFoundError as err:               # an optional extra that is not installed
            if err.name != "gymnasium":
                raise
    assert len(modules) >= 8, [m.__name__ for m in modules]
    kept = [f"{m.__name__}.{attr} is navmem.{name}" for m in modules for attr, obj in vars(m).items()
            for name in names if obj is getattr(navmem, name)]
    assert kept == [], f"these lab names would escape --impl (use navmem.NAME at call time): {kept}"


def test_a_right_file_passes_every_selection(tmp_path):
    files = sorted({f for a in ASSIGNMENTS.values() for f in a["files"]})
    every = " or ".join(f"({a['k']})" for a in ASSIGNMENTS.values())
    code, out = grade(tmp_path, [*files, "-k", every], RIGHT)
    assert code == 0, out[-3000:]
    assert "graded with --impl: belief_predict, belief_update, dyna_q_step, in_window, lvq2_update, q_update, " \
           "smdp_update, turned_angle_class, vq_update from" in out
    assert " passed" in out and "failed" not in out


@pytest.mark.parametrize("name, mistake", [(n, m) for n, ms in WRONG.items() for m in ms],
                         ids=[f"{n}: {m}" for n, ms in WRONG.items() for m in ms])
def test_a_wrong_rule_fails_its_selection(tmp_path, name, mistake):
    code, out = grade(tmp_path, pytest_args(name), WRONG[name][mistake])
    assert code == 1, out[-3000:]                      # 1: tests ran and some failed (not a usage error)
    assert " failed" in out


def test_the_instructors_guide_prints_every_command():
    guide = (ROOT / "docs" / "guide" / "instructors.rst").read_text()
    for name in ASSIGNMENTS:
        assert command(name) in guide, command(name)


@pytest.mark.parametrize("code, words", [
    ("import numpy as np\nfrom navmem import q_update\n", "defines none of navmem's functions; the assignments are "
                                                          "lvq2_update, vq_update, q_update"),
    ("def q_update(q, s, a, r, s2, alpha, gamma, terminal=False):\n    return 0.0\n",
     "q_update(q, s, a, r, s2, alpha, gamma, terminal) must take the parameters of navmem's: "
     "q_update(q, s, a, reward, s_next, alpha, gamma, terminal)"),
    ("def q_update(:\n", "cannot be imported: SyntaxError"),
])
def test_a_file_that_cannot_be_graded_says_why(tmp_path, code, words):
    status, out = grade(tmp_path, ["tests/test_learning.py", "-k", "q_update"], code)
    assert status == 4 and words in out, out[-2000:]      # 4: a usage error


def test_without_impl_the_tests_use_navmems_own_rules():
    out = subprocess.run([sys.executable, "-m", "pytest", "tests/test_learning.py", "-k", "smdp", *QUIET],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and "2 passed" in out.stdout and "--impl" not in out.stdout


# For each sheet of the guide: a mistake it must catch (one of WRONG's, in a rule the sheet hands out).
SHEET_MISTAKES = {"lvq2": ("lvq2_update", "signs swapped"), "q_turned": ("turned_angle_class", "rounds to the nearest arc"),
                  "belief": ("belief_update", "the transition read backwards")}


def _run_sheet(sheet, student):
    """Run the sheet's command exactly as the guide prints it, on a student's file, from the checkout's root."""
    args = shlex.split(sheet_command(sheet, str(student)))
    assert args[:3] == ["python", "-m", "pytest"]
    out = subprocess.run([sys.executable, *args[1:], *QUIET], cwd=ROOT, capture_output=True, text=True, timeout=300)
    return out.returncode, out.stdout + out.stderr


@pytest.mark.parametrize("sheet", list(SHEETS))
def test_each_sheets_command_passes_a_right_file_and_fails_a_broken_one(tmp_path, sheet):
    guide = (ROOT / "docs" / "guide" / "instructors.rst").read_text()
    assert f"Sheet {list(SHEETS).index(sheet) + 1}: {SHEETS[sheet]['title']}" in guide and sheet_command(sheet) in guide, sheet_command(sheet)
    for name in SHEETS[sheet]["assignments"]:
        for function in (name, *ASSIGNMENTS[name]["also"]):
            assert f"``{function}(" in guide, f"the sheet names {function} and its parameters"
    right = tmp_path / "right.py"
    right.write_text(RIGHT)
    code, out = _run_sheet(sheet, right)
    assert code == 0 and " passed" in out and "graded with --impl" in out, out[-3000:]
    name, mistake = SHEET_MISTAKES[sheet]
    assert name in SHEETS[sheet]["assignments"]
    broken = tmp_path / "broken.py"
    broken.write_text(textwrap.dedent(WRONG[name][mistake]))
    code, out = _run_sheet(sheet, broken)
    assert code == 1 and " failed" in out, out[-3000:]
