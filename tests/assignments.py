"""The rules a course can blank, and the tests that grade each.

Every entry is a short pure function of navmem.py with its formula in its docstring. A student
writes their own version in a file of their own, under the same name and with the same
parameters, and the tests that pin the rule grade it:

    python -m pytest tests/test_learning.py -k "q_update or q_learning" --impl student_rules.py

(``--impl`` is defined in tests/conftest.py.) The "For instructors" table of the guide (docs/guide/instructors.rst), tutorial 10
and tests/test_grading.py all read this one list; test_grading checks that every selection
passes on a correct file and fails on a wrong one.
"""

ASSIGNMENTS = {
    "lvq2_update": {
        "also": ("in_window",),
        "rule": "the LVQ2 rule",
        "formula": "if class(m_i) ≠ y = class(m_j) and min(d_i/d_j, d_j/d_i) > (1-w)/(1+w): "
                   "m_i ← m_i − α(x − m_i), m_j ← m_j + α(x − m_j)",
        "section": "4. Processing Image Module, LVQ rules",
        "files": ("tests/test_pim.py",),
        "k": "window or lvq2 and not lvq21 or next_nearest",
    },
    "vq_update": {
        "also": (),
        "rule": "the Kohonen VQ update",
        "formula": "c = argmin_k ‖x − m_k‖; n_c ← n_c + 1; m_c ← m_c + (x − m_c)/n_c",
        "section": "4. Processing Image Module, Kohonen VQ",
        "files": ("tests/test_pim.py",),
        "k": "vq_update",
    },
    "q_update": {
        "also": (),
        "rule": "the Q update (the paper's eq. 1)",
        "formula": "Q(s,a) + α[R + γ max_a' Q(s',a') − Q(s,a)]; the target is R alone at a terminal s'",
        "section": "5. Learning core",
        "files": ("tests/test_learning.py",),
        "k": "q_update or q_learning",
    },
    "dyna_q_step": {
        "also": ("DynaModel",),
        "rule": "the Dyna planning step",
        "formula": "the Q update; Model(s,a) ← (R, s', terminal); then n times: a remembered (s,a) "
                   "and one of its outcomes, the Q update",
        "section": "5. Learning core",
        "files": ("tests/test_learning.py",),
        "k": "dyna",
    },
    "smdp_update": {
        "also": (),
        "rule": "the SMDP update of the upper level",
        "formula": "Q(s,o) + α[Σ_{i<k} γ^i r_{i+1} + γ^k max_o' Q(s',o') − Q(s,o)]",
        "section": "5. Learning core",
        "files": ("tests/test_learning.py", "tests/test_coordinator.py"),
        "k": "smdp",
    },
    "turned_angle_class": {
        "also": (),
        "rule": "the turned-angle binning",
        "formula": "k = ⌊(θ mod 2π) · arcs / 2π⌋, the arc of 360° that holds the turned angle θ",
        "section": "6. Memory",
        "files": ("tests/test_learning.py",),
        "k": "turned_angle",
    },
    "belief_update": {
        "also": ("belief_predict",),
        "rule": "the belief update (a discrete Bayes filter over places)",
        "formula": "predict: b̄(x') = Σ_x T[x', x] b(x), normalised; update on a percept z: "
                   "b(x) = η P(z | x) b̄(x), η = 1 / Σ_x P(z | x) b̄(x); NavmemError when a sum is 0",
        "section": "6. Memory",
        "files": ("tests/test_memory.py",),
        "k": "filter_agrees or dead_end or impossible or misread",
    },
}

# The assignment sheets of the guide (docs/guide/instructors.rst): each hands out one or more of
# the rules above, and is graded by their selections together.
SHEETS = {
    "lvq2": {"title": "the LVQ2 rule", "assignments": ("lvq2_update",)},
    "q_turned": {"title": "the Q-learning update with the turned angle",
                 "assignments": ("q_update", "turned_angle_class")},
    "belief": {"title": "the belief update", "assignments": ("belief_update",)},
}


def pytest_args(name: str, impl: str | None = None) -> list:
    """The pytest arguments that grade one assignment, on ``impl`` (a student's file) if given."""
    a = ASSIGNMENTS[name]
    return [*a["files"], "-k", a["k"]] + (["--impl", impl] if impl else [])


def command(name: str, impl: str = "student_rules.py") -> str:
    """The command line that grades one assignment, as the instructors' guide prints it."""
    a = ASSIGNMENTS[name]
    return f'python -m pytest {" ".join(a["files"])} -k "{a["k"]}" --impl {impl}'


def sheet_args(sheet: str, impl: str | None = None) -> list:
    """The pytest arguments that grade one assignment sheet: its rules' test files and selections."""
    names = SHEETS[sheet]["assignments"]
    files = [f for n in names for f in ASSIGNMENTS[n]["files"]]
    k = " or ".join(f"({ASSIGNMENTS[n]['k']})" for n in names) if len(names) > 1 else ASSIGNMENTS[names[0]]["k"]
    return [*dict.fromkeys(files), "-k", k] + (["--impl", impl] if impl else [])


def sheet_command(sheet: str, impl: str = "student_rules.py") -> str:
    """The command line that grades one sheet, as the guide prints it."""
    args = sheet_args(sheet)
    return f'python -m pytest {" ".join(args[:-2])} -k "{args[-1]}" --impl {impl}'
