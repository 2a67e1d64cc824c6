# %% [markdown]
# # Tutorial 10 (for instructors): turning a rule into an assignment
#
# navmem keeps every learning rule of the paper's system as a short pure
# function with its formula in its docstring: the LVQ2 rule, the Kohonen
# VQ update, the Q update, the Dyna planning step, the SMDP update, the
# turned-angle binning. Each is pinned by tests (values computed by hand,
# and comparisons with navmem's vectorised code). That makes an
# assignment in three steps:
#
# 1. give the students the function's signature and docstring, its body
#    blanked;
# 2. they write it in a file of their own, `student_rules.py`;
# 3. the tests that pin the rule grade their file:
#    `python -m pytest tests/test_learning.py -k "q_update or q_learning" --impl student_rules.py`.
#
# `--impl` (in tests/conftest.py) replaces navmem's function by the
# student's for that run, everywhere in navmem: navmem's own Dyna planning
# then calls the student's Q update, so the tests that use it grade it too.
# Without `--impl` the same tests check navmem itself.
#
# This tutorial does it for the Q update: a blank, a wrong answer and a
# right one, graded. It needs a checkout of navmem (the `tests/` folder);
# it writes the students' files and a grade sheet to `tutorials/output/`
# (or `$NAVMEM_OUT`).

# %%
import csv
import inspect
import runpy
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import navmem

from tutorial import OUT, TUTORIALS

# %% [markdown]
# Grading runs navmem's own tests (`tests/` of the checkout), so this
# tutorial needs a checkout of navmem, not only the installed package.

# %%
ROOT = next((p for p in (TUTORIALS.parent, Path(navmem.__file__).resolve().parent)
             if (p / "tests" / "assignments.py").is_file()), None)
if ROOT is None:
    raise SystemExit("this tutorial grades with navmem's tests: run it from a checkout of navmem "
                     "(git clone ..., then python tutorials/t10_instructors.py)")
ASSIGNMENTS = runpy.run_path(str(ROOT / "tests" / "assignments.py"))["ASSIGNMENTS"]
print("navmem checkout:", ROOT)

# %% [markdown]
# ## The rules a course can blank
# `tests/assignments.py` lists them, with the tests that grade each. The
# README's "For instructors" section prints the same table.

# %%
for name, a in ASSIGNMENTS.items():
    also = f" (and {', '.join(a['also'])})" if a["also"] else ""
    print(f"{name}{also}: {a['rule']}, navmem.py section {a['section']}")
    print(f"    {a['formula']}")
    print(f'    python -m pytest {" ".join(a["files"])} -k "{a["k"]}" --impl student_rules.py')

# %% [markdown]
# ## Step 1: the blank
# The function the students will write, as navmem has it:

# %%
print(inspect.getsource(navmem.q_update))

# %% [markdown]
# A blank keeps the signature (the tests pass some arguments by name, and
# `--impl` refuses a function whose parameters are named otherwise) and
# the docstring (it holds the formula), and replaces the body. This cell
# writes one for any of the rules.

# %%
def blank(function) -> str:
    """Source of a blanked copy of ``function``: its signature and docstring, a body to write."""
    sig = inspect.signature(function)
    bare = sig.replace(parameters=[p.replace(annotation=p.empty) for p in sig.parameters.values()],
                       return_annotation=sig.empty)                   # no type hints: less to read
    doc = textwrap.indent('"""' + inspect.getdoc(function) + '\n"""', "    ")
    return (f"def {function.__name__}{bare}:\n{doc}\n"
            f'    raise NotImplementedError("write {function.__name__} here")\n')


students = OUT / "t10_students"
students.mkdir(exist_ok=True)
header = '"""My navmem assignment: the Q update."""\nimport numpy as np\n\n\n'
(students / "blank.py").write_text(header + blank(navmem.q_update))
print((students / "blank.py").read_text())

# %% [markdown]
# ## Step 2: two students' answers
# One forgets that nothing follows a terminal state (the target is R alone
# there); the other gets it right.

# %%
(students / "alice.py").write_text(header + textwrap.dedent('''\
    def q_update(q, s, a, reward, s_next, alpha, gamma, terminal=False):
        """Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]."""
        return q[s][a] + alpha * (reward + gamma * np.max(q[s_next]) - q[s][a])
    '''))
(students / "bob.py").write_text(header + textwrap.dedent('''\
    def q_update(q, s, a, reward, s_next, alpha, gamma, terminal=False):
        """Q(S, A) + alpha [R + gamma max_a Q(S', a) - Q(S, A)]; the target is R alone at the end."""
        target = reward if terminal else reward + gamma * np.max(q[s_next])
        return float(q[s][a] + alpha * (target - q[s][a]))
    '''))

# %% [markdown]
# ## Step 3: grade them
# The command is the README's; `--junitxml` keeps each test's result for
# the grade sheet, and `-p no:cacheprovider` keeps pytest from writing its
# cache into the checkout.

# %%
def grade(name: str, student: Path) -> dict:
    """Run the tests of assignment ``name`` on a student's file: {test: passed?}, and pytest's last line."""
    a = ASSIGNMENTS[name]
    report = OUT / f"t10_{student.stem}.xml"
    args = [sys.executable, "-m", "pytest", *a["files"], "-k", a["k"], "--impl", str(student),
            "-p", "no:cacheprovider", f"--junitxml={report}"]
    out = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=300)
    results = {}
    if report.exists():
        for case in ET.parse(report).getroot().iter("testcase"):
            failed = case.find("failure") is not None or case.find("error") is not None
            results[case.get("name")] = not failed
    lines = [line for line in out.stdout.splitlines() if line.strip()]
    return {"returncode": out.returncode, "results": results, "summary": lines[-1] if lines else out.stderr}


sheet = {}
for student in ("blank", "alice", "bob"):
    sheet[student] = grade("q_update", students / f"{student}.py")
    r = sheet[student]
    print(f"{student:6s}: {sum(r['results'].values())}/{len(r['results'])} tests passed "
          f"(pytest exit {r['returncode']}): {r['summary']}")
assert sheet["bob"]["returncode"] == 0 and sheet["alice"]["returncode"] == 1 and sheet["blank"]["returncode"] == 1

# %% [markdown]
# Alice's answer fails the hand-computed terminal update and passes the
# other two. They run Q-learning on a chain whose end state is never
# updated: its values stay zero, so bootstrapping from it adds nothing and
# the bug hides. That is why each rule has a test with numbers worked out
# by hand. pytest's report names the failing test and shows the numbers
# (run the command yourself to see it); the grade sheet keeps the names:

# %%
for test, passed in sheet["alice"]["results"].items():
    print(f"  {'pass' if passed else 'FAIL'}  {test}")

# %% [markdown]
# ## The grade sheet
# One row per test, one column per student, for the whole class at once;
# and a CSV to import into the course's gradebook.

# %%
tests = list(sheet["bob"]["results"])
grid = np.array([[sheet[s]["results"].get(t, False) for s in sheet] for t in tests], float)
fig, ax = plt.subplots(figsize=(8, 1.6 + 0.45 * len(tests)), layout="constrained")
ax.imshow(grid, cmap=plt.get_cmap("RdYlGn"), vmin=-0.2, vmax=1.2, aspect="auto")
for (i, j), v in np.ndenumerate(grid):
    ax.text(j, i, "pass" if v else "fail", ha="center", va="center", fontsize=9)
ax.set_xticks(range(len(sheet)), [f"{s}.py\n{int(grid[:, j].sum())}/{len(tests)}" for j, s in enumerate(sheet)])
ax.set_yticks(range(len(tests)), tests, fontsize=8)
ax.xaxis.tick_top()
fig.suptitle('grade sheet of assignment q_update\n'
             'python -m pytest tests/test_learning.py -k "q_update or q_learning" --impl FILE', fontsize=9)
fig.savefig(OUT / "t10_grade_sheet.png", dpi=110)
plt.close(fig)
print("wrote", OUT / "t10_grade_sheet.png")

with open(OUT / "t10_grades.csv", "w", newline="") as f:
    writer = csv.writer(f)
    writer.writerow(["student", "assignment", "passed", "tests"])
    for s, r in sheet.items():
        writer.writerow([s, "q_update", sum(r["results"].values()), len(r["results"])])
print((OUT / "t10_grades.csv").read_text())

# %% [markdown]
# ## The other rules
# The same three steps work for each rule of the table above: `blank(navmem.smdp_update)`,
# `blank(navmem.turned_angle_class)`, and so on. Points to know:
#
# - `lvq2_update` uses `in_window`; a student file may define either or
#   both, and the LVQ2 selection grades both. Its tests include one that
#   runs the student's one-sample rule step for step beside navmem's
#   vectorised trainer (`train_codebooks`), on random data.
# - `dyna_q_step` is graded with navmem's `DynaModel`; a file may also
#   define its own `DynaModel` (say, a subclass that plans differently),
#   and the same selection then grades that.
# - The guard in `smdp_update` (a behaviour of no steps is an error) is
#   graded too: keep it in the blank, or tell the students.
# - `--impl` replaces any name of navmem's public API that the file
#   defines, so a file that solves several assignments can be graded for
#   all of them at once: join the `-k` expressions with `or` and list all
#   their test files.
# - `tests/test_grading.py` checks that each selection passes on a right
#   file and fails on classic mistakes (γ instead of γ^k in the SMDP update,
#   a window on squared distances, ...). Add your students' favourite
#   mistakes there.

# %% [markdown]
# ## Exercises
#
# 1. Blank another rule from `tests/assignments.py` (say `q_target`), write a
#    wrong answer that passes some of its tests, and find which test catches
#    it.
# 2. Write the grade sheet as a CSV for a class of three students' files and
#    open it in a spreadsheet: what does each column hold?
# 3. Read the three assignment sheets of the guide's "For instructors" page
#    and run one of their commands on your own answer from tutorial 3, 6 or
#    12.
