"""navmem_lab.sweeps: one experiment over many seeds and settings, and what it measured.

A sweep runs an experiment (the memory or Dyna ablation, or a grid of settings) over many seeds,
one run a task: sweep_run(spec, setting, behaviour, seed) learns one behaviour with one setting
and one seed, tests it and returns one row. Rows go to a CSV or JSON Lines file as they arrive,
so an interrupted sweep resumes. The runs go to any concurrent.futures executor: a pool of local
processes (local_executor) or a Dask cluster (dask_executor, the optional extra "dask"). The
aggregate is a mean with a 95% interval over seeds (mean_interval and bootstrap_interval, from
navmem_lab.stats).

Uses from navmem.py: train_behaviour, BehaviourLearner.test and SUCCESS_OUTCOMES (8. Coordinator),
LearningSettings (5. Learning core), BehaviourSettings and the behaviour registry (7, 8), load_map (1).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import dataclasses
import io
import itertools
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from navmem import (
    REWARD_SET_NAMES,
    SUCCESS_OUTCOMES,
    Activation,
    Behaviour,
    BehaviourLearner,
    BehaviourSettings,
    LearningSettings,
    NavmemError,
    PIMPerception,
    behaviour_registry,
    check_choice,
    check_range,
    load_map,
    one_line,
    scenarios,
    train_behaviour,
)
from navmem_lab.model_files import check_writable
from navmem_lab.progress import progress_bar
from navmem_lab.stats import bootstrap_interval, mean_interval
from navmem_lab.training import train_pim


def learned_after(history: Sequence[Activation], run: int = 5) -> int | None:
    """Activations until the first ``run`` successes in a row while learning (None: never)."""
    streak = 0
    for k, a in enumerate(history, start=1):
        streak = streak + 1 if a.outcome in SUCCESS_OUTCOMES else 0
        if streak == run:
            return k
    return None


# -- Sweeps: one experiment over many seeds, in parallel -----------------------
# A sweep runs an experiment (an ablation, a grid of settings) over many
# seeds. One run is one task: sweep_run(spec, setting, behaviour, seed), a pure
# top-level function that learns one behaviour with one setting and one seed,
# tests it and returns one row. The same arguments give the same row, bit for
# bit, in this process, in a pool of local processes or on a Dask cluster (all
# but "seconds", the run's time). sweep() hands the runs to a concurrent.futures
# executor and appends every row to a CSV or JSON Lines file the moment it
# arrives, so an interrupted sweep keeps what finished and, run again, resumes.

SWEEP_EXPERIMENTS = {
    "memory": "the turned angle's worth: blind behaviours learn with 8 arcs and with 1 (no memory)",
    "dyna": "Dyna's worth: 5 planning steps after every decision, and none (plain Q-learning)",
    "grid": "a grid of LearningSettings and BehaviourSettings values (--set FIELD=V1,V2,...)",
}  #: The experiments a sweep runs, by name, and what each one measures.
_SWEEP_AXIS = {"memory": ("arcs", (8, 1)), "dyna": ("planning_steps", (5, 0))}   # what an ablation varies
_SWEEP_METRIC = {"memory": "success", "dyna": "learned_after", "grid": "success"}  # what its table shows
_SWEEP_BEHAVIOURS = ("cross_corridor", "curve_turn_right")      # one at sight, one blind

SWEEP_METRICS = {
    "success": "test success (fraction of test activations that did what the behaviour is for)",
    "learned_after": "activations of learning until 5 successes in a row (all of them if never)",
    "activations": "activations while learning",
    "test_reward": "reward of a test activation (mean)",
    "test_contacts": "contacts of a test activation (mean decisions touching a wall)",
}
"""The measures of a run a sweep's table and plot can show, and what each one is."""

SWEEP_FORMATS = (".csv", ".jsonl")
"""Files a sweep writes: CSV with a header row, or JSON Lines (one object a line)."""

# The columns of a row around the settings varied: what the sweep is, which run, what it measured.
_ROW_SPEC = ("experiment", "map", "iterations", "tests")
_ROW_RESULT = ("seed", "activations", "learned_after", "success", "test_reward", "test_contacts", "seconds")
_ROW_TYPES = {"experiment": str, "map": str, "behaviour": str, "iterations": int, "tests": int, "seed": int,
              "activations": int, "learned_after": int, "success": float, "test_reward": float,
              "test_contacts": float, "seconds": float}
SWEEP_VIEWS = {
    "oracle": "the oracle view (the class of view of the true distance profile, 27 classes)",
    "classifier": "the View Classifier (the class of view from the stereo cameras, PIM of seed 0)",
}
"""What a sweep's behaviours learn and are tested through (the class of region is the true one)."""
SWEEP_TIMING = ("seconds",)
"""Row columns that measure time, not learning: the only ones that differ between two runs of a seed."""


def sweep_fields() -> dict:
    """The settings a sweep can vary: field name -> (settings class, type of its value), every field of
    LearningSettings and BehaviourSettings (curves reads their defaults from the classes too)."""
    return {f.name: (cls, type(f.default)) for cls in (LearningSettings, BehaviourSettings)
            for f in dataclasses.fields(cls)}


def _setting_value(name: str, value, kind: type):
    """``value`` (a Python value, or text from the command line) as setting ``name`` of type ``kind``."""
    if isinstance(value, str):
        text = value.strip().lower()
        try:
            if kind is bool:
                value = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}[text]
            elif kind is not str:
                value = kind(text)
        except (KeyError, ValueError):
            what = {bool: "true or false", int: "an integer", float: "a number"}[kind]
            raise NavmemError(f"{name} = {value!r}: it must be {what}") from None
    elif kind is float and isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        value = float(value)
    elif kind is int and isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        value = int(value)
    if isinstance(value, str) and kind is str:
        value = value.strip()
    if type(value) is not kind:
        what = {bool: "true or false", int: "an integer", float: "a number", str: "a name"}[kind]
        raise NavmemError(f"{name} = {value!r}: it must be {what}")
    return value


def parse_sweep_setting(text: str) -> tuple:
    """'alpha=0.3,0.45,0.6' (the command line's --set) -> ('alpha', ('0.3', '0.45', '0.6'))."""
    name, eq, values = text.partition("=")
    if not eq or not name.strip() or not values.strip():
        raise NavmemError(f"--set {text!r}: write FIELD=VALUE,VALUE,..., e.g. --set alpha=0.3,0.45,0.6")
    return name.strip(), tuple(v.strip() for v in values.split(","))


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: an experiment, the settings it varies, behaviours, seeds and budgets.

    Every combination of the grid's values is one setting; every setting,
    behaviour and seed is one run. The ablations vary one setting themselves
    (memory: arcs 8 and 1; dyna: planning_steps 5 and 0) and may be given more.

    >>> SweepSpec("grid", {"alpha": (0.3, 0.6), "arcs": (1, 8)}, seeds=3, iterations=300)
    """

    experiment: str = "grid"
    """One of SWEEP_EXPERIMENTS."""
    grid: tuple = ()
    """The settings varied: {field: values} or ((field, values), ...) over the fields of
    LearningSettings and BehaviourSettings; stored as a tuple of (field, tuple of values)."""
    behaviours: tuple = ()
    """Behaviour names (empty: the experiment's own, as `navmem ablate` picks them)."""
    seeds: int = 5
    """Seeds 0 .. seeds-1 of every setting and behaviour."""
    iterations: int = 10_000
    """Decisions of learning in a run (the paper's "10000 epochs")."""
    tests: int = 40
    """Test activations after learning (exploration off), with seed + 1000 as `navmem ablate`."""
    map: str = "paper"
    """A bundled map's name or a map file (on a cluster, a file every worker can read)."""
    budgets: tuple = ()
    """Learning curves: greedy test success (``tests`` fresh scenarios, exploration off) after each
    of these numbers of decisions, one column success_N each; the run learns up to the last one
    (which then replaces ``iterations``). Empty: one test, after ``iterations``."""
    keep: int = 0
    """Validation scenarios of keep_best (0: none): every 1,000 decisions (and at every budget) the
    frozen greedy table is tried on ``keep`` validation scenarios and the best is kept; the row then
    has kept_success, the kept table's success on the same fresh test scenarios as the final one,
    beside its validation score kept_validation (the selection's optimism is their gap)."""
    view: str = "oracle"
    """What the behaviours learn and are tested through (a key of SWEEP_VIEWS)."""

    def __post_init__(self):
        check_choice("SweepSpec", "experiment", self.experiment, tuple(SWEEP_EXPERIMENTS))
        check_choice("SweepSpec", "view", self.view, tuple(SWEEP_VIEWS))
        check_range("SweepSpec", "keep", self.keep, 0, 100_000, integer=True)
        budgets = (self.budgets,) if isinstance(self.budgets, int) else tuple(self.budgets)
        for b in budgets:
            check_range("SweepSpec", "budgets", b, 1, 10_000_000, integer=True)
        if list(budgets) != sorted(set(budgets)):
            raise NavmemError(f"SweepSpec.budgets = {budgets}: give increasing numbers of decisions, each once")
        object.__setattr__(self, "budgets", tuple(int(b) for b in budgets))
        if budgets:
            object.__setattr__(self, "iterations", int(budgets[-1]))
        fields, grid = sweep_fields(), []
        given = self.grid.items() if isinstance(self.grid, dict) else self.grid
        if self.experiment in _SWEEP_AXIS:
            grid.append(_SWEEP_AXIS[self.experiment])
        for item in given:
            if not (isinstance(item, (tuple, list)) and len(item) == 2):
                raise NavmemError(f"SweepSpec.grid: {item!r} is not a (field, values) pair")
            name, values = item
            if name not in fields:
                known = "; ".join(f"{', '.join(n for n, (c, _) in fields.items() if c is cls)} ({cls.__name__})"
                                  for cls in (LearningSettings, BehaviourSettings))
                raise NavmemError(f"--set {name}: no such setting; the settings a sweep can vary are {known}")
            if self.experiment in _SWEEP_AXIS and name == _SWEEP_AXIS[self.experiment][0]:
                raise NavmemError(f"--set {name}: the {self.experiment} ablation varies it itself "
                                  f"({', '.join(map(str, grid[0][1]))}); use the grid experiment to choose its values")
            if any(name == n for n, _ in grid):
                raise NavmemError(f"--set {name}: given twice")
            values = (values,) if isinstance(values, (str, int, float)) else tuple(values)
            if not values:
                raise NavmemError(f"--set {name}: give at least one value")
            cls, kind = fields[name]
            values = tuple(_setting_value(name, v, kind) for v in values)
            if len(set(values)) < len(values):
                raise NavmemError(f"--set {name}: a value is repeated in {', '.join(map(str, values))}")
            for v in values:                    # the settings' own checks name the field and its range
                cls(**{name: v})
            grid.append((name, values))
        if not grid:
            raise NavmemError("the grid experiment needs a setting to vary: --set FIELD=V1,V2,... "
                              "(e.g. --set alpha=0.3,0.45,0.6)")
        object.__setattr__(self, "grid", tuple(grid))
        check_range("SweepSpec", "seeds", self.seeds, 1, 100_000, integer=True)
        check_range("SweepSpec", "iterations", self.iterations, 1, None, integer=True)
        check_range("SweepSpec", "tests", self.tests, 1, 100_000, integer=True)
        registry, m = behaviour_registry(), load_map(self.map)
        if self.behaviours:
            names = (self.behaviours,) if isinstance(self.behaviours, str) else tuple(self.behaviours)
        elif self.experiment == "memory":
            names = tuple(b.name for b in registry if "class_of_turned_angle" in b.inputs and b.exit != "away"
                          and scenarios(m, b))          # turn_back remembers too, but applies only in dead ends
        else:
            names = _SWEEP_BEHAVIOURS
        for name in names:
            if not scenarios(m, registry[name]):
                raise NavmemError(f"behaviour {name!r} applies nowhere on map {m.name!r}")
        if len(set(names)) < len(names):
            raise NavmemError(f"SweepSpec.behaviours: a behaviour is repeated in {', '.join(names)}")
        object.__setattr__(self, "behaviours", names)

    @property
    def axes(self) -> tuple:
        """The names of the settings varied, in order."""
        return tuple(name for name, _ in self.grid)

    @property
    def columns(self) -> tuple:
        """The columns of a row of this sweep."""
        return _ROW_SPEC + ("behaviour",) + self.axes + _ROW_RESULT + self.extra_columns

    @property
    def extra_columns(self) -> tuple:
        """The columns after the usual ones: what the rows learned through, the curve's, keep_best's."""
        return (("view",) + tuple(f"success_{b}" for b in self.budgets)
                + (("kept_success", "kept_validation", "kept_at") if self.keep else ()))

    @property
    def reward_set(self) -> str:
        """The reward set of the runs, by its name in navmem (or 'varied' when the grid varies it)."""
        return "varied (see the rewards column)" if "rewards" in self.axes else REWARD_SET_NAMES[
            BehaviourSettings().rewards]

    @property
    def metric(self) -> str:
        """What the table and the plot show by default (a key of SWEEP_METRICS)."""
        return _SWEEP_METRIC[self.experiment]

    def settings(self) -> list:
        """Every combination of the grid's values: a list of ((field, value), ...)."""
        return [tuple(zip(self.axes, values)) for values in itertools.product(*(v for _, v in self.grid))]

    def runs(self) -> list:
        """Every run of the sweep, (setting, behaviour, seed), by behaviour, then setting, then seed."""
        return [(setting, b, seed) for b in self.behaviours for setting in self.settings()
                for seed in range(self.seeds)]

    def __repr__(self):
        grid = "; ".join(f"{n}={','.join(map(str, v))}" for n, v in self.grid)
        n = len(self.behaviours)
        return (f"SweepSpec({self.experiment}: {grid}; {n} behaviour{'s' if n > 1 else ''}; seeds 0-{self.seeds - 1}; "
                f"{len(self.runs())} runs of {self.iterations} decisions and {self.tests} tests on {self.map!r})")


def sweep_run(spec: SweepSpec, setting: tuple, behaviour, seed: int) -> dict:
    """One run of a sweep: ``behaviour`` (a Behaviour or its name) learns with ``setting`` and
    ``seed`` and is tested; returns its row.

    A pure function of its arguments, at the top level so that executors can
    send it to other processes: the same arguments give the same row, bit for
    bit, wherever it runs, except "seconds", the run's wall-clock time [s].
    The learning and test seeds are those of `navmem ablate`.
    """
    t0 = time.perf_counter()
    values = dict(setting)
    learning, settings = _run_settings(setting)
    b = behaviour if isinstance(behaviour, Behaviour) else behaviour_registry()[behaviour]
    perceive = _perception(spec)
    extra = {"view": spec.view}
    if spec.budgets or spec.keep:
        learner, test, extra = _curve_run(spec, b, seed, learning, settings, perceive)
    else:
        learner = train_behaviour(spec.map, b, spec.iterations, perceive, seed=seed, learning=learning,
                                  settings=settings)
        test = learner.test(spec.tests, seed=seed + 1000)
    return {"experiment": spec.experiment, "map": learner.world.map.name, "iterations": spec.iterations,
            "tests": spec.tests, "behaviour": b.name, **values, "seed": seed,
            "activations": len(learner.history), "learned_after": learned_after(learner.history),
            "success": _success(test), "test_reward": float(np.mean([a.reward for a in test])),
            "test_contacts": float(np.mean([a.contacts for a in test])),
            "seconds": time.perf_counter() - t0, **extra}


# -- times up front ----------------------------------------------------------------------
# A heavy command says how long it will take before it starts: its decisions (learning and
# tests, known from its budget) times the seconds a decision takes, measured on a short run like
# its first, over its workers. --help quotes the same from RUN_SECONDS_PER_DECISION.

RUN_SECONDS_PER_DECISION = 0.27e-3
"""Seconds a decision of a sweep's run takes on the project's 2-core machine, two runs at once, its
tests included: `navmem ablate memory --seeds 1` (22 runs of about 11,600 decisions on 2 workers) took
34 s there, idle (it took 1.3 ms a decision, 339 s for --seeds 2, before issue 23 made learning quicker)."""
TEST_DECISIONS = 40
"""Decisions a test activation takes, about (what an estimate counts for each test)."""


def run_decisions(spec: SweepSpec) -> int:
    """Decisions one run of ``spec`` makes, about: its learning and its tests (at every budget of a curve)."""
    tests = spec.tests * max(1, len(spec.budgets)) + (spec.keep * spec.iterations // 1000 if spec.keep else 0)
    return (max(spec.budgets) if spec.budgets else spec.iterations) + TEST_DECISIONS * tests


def seconds_per_decision(spec: SweepSpec, decisions: int = 300) -> float:
    """Seconds a decision takes here and now [s]: one short run like the sweep's first (its setting,
    behaviour and seed; ``decisions`` of learning and 2 tests), timed."""
    setting, b, seed = spec.runs()[0]
    learning, settings = _run_settings(setting)
    t0 = time.perf_counter()
    learner = train_behaviour(spec.map, b, decisions, _perception(spec), seed=seed, learning=learning,
                              settings=settings)
    learner.test(2, seed=seed + 1000)
    return (time.perf_counter() - t0) / (decisions + 2 * TEST_DECISIONS)


PROBE_SECONDS_PER_DECISION = 0.205e-3
"""probe_rate() on the project's 2-core machine, idle, when the times of reproduce and of demo --train
that their --help quotes were measured (REPRODUCE_SECONDS, TRAIN_ROBOT_SECONDS) [s]."""


def probe_rate() -> float:
    """How fast this machine learns now [s a decision]: the quicker of two seconds_per_decision of the
    memory ablation's first run, about 0.2 s (the first in a process also pays for finding the plugins)."""
    return min(seconds_per_decision(SweepSpec("memory")) for _ in range(2))


def scaled_estimate(seconds_there: float, what: str, per_decision: float | None = None, after: str = "") -> tuple:
    """(seconds, "estimated time: about N (WHAT, R ms a decision measured now AFTER)") of work that took
    ``seconds_there`` on the project's 2-core machine at PROBE_SECONDS_PER_DECISION, scaled by a decision's
    time measured now (``per_decision``, default probe_rate()): reproduce_time, train_robot_time and
    localisation_time."""
    rate = probe_rate() if per_decision is None else per_decision
    seconds = seconds_there * rate / PROBE_SECONDS_PER_DECISION
    return seconds, (f"estimated time: {format_duration(seconds)} ({what}, {1e3 * rate:.2f} ms a decision "
                     f"measured now{after})")


def sweep_time(spec: SweepSpec, workers: int | None = None, per_decision: float | None = None) -> tuple:
    """(seconds, a line saying so) that the runs of ``spec`` will take on ``workers`` local processes
    (default: one a core), at ``per_decision`` [s] (default: measured now by seconds_per_decision)."""
    if workers is not None:                      # a wrong count is refused before any probe runs
        check_range("sweep", "workers", workers, 0, 1024, integer=True)
    runs = len(spec.runs())
    n = max(1, min(runs, default_workers() if workers is None else max(1, workers)))
    rate = seconds_per_decision(spec) if per_decision is None else per_decision
    seconds = math.ceil(runs / n) * run_decisions(spec) * rate
    return seconds, (f"estimated time: {format_duration(seconds)} ({runs} runs of about "
                     f"{run_decisions(spec):,} decisions on {n} worker{'s' if n > 1 else ''}, "
                     f"{1e3 * rate:.2f} ms a decision measured now)")


def format_duration(seconds: float) -> str:
    """'about 40 s', 'about 6 min', 'about 1.2 h'."""
    if seconds < 90:
        return f"about {max(1, round(seconds))} s"
    if seconds < 5400:
        return f"about {round(seconds / 60)} min"
    return f"about {seconds / 3600:.1f} h"


def help_time(spec: SweepSpec, workers: int = 2) -> str:
    """What --help says a sweep takes on the project's 2-core machine (RUN_SECONDS_PER_DECISION)."""
    runs = len(spec.runs())
    seconds = math.ceil(runs / min(workers, runs)) * run_decisions(spec) * RUN_SECONDS_PER_DECISION
    return f"{format_duration(seconds)} on the project's 2-core machine ({runs} runs)"


def _run_settings(setting: tuple) -> tuple:
    """(LearningSettings, BehaviourSettings) of a run's setting ((field, value), ...)."""
    values, fields = dict(setting), sweep_fields()
    return (LearningSettings(**{k: v for k, v in values.items() if fields[k][0] is LearningSettings}),
            BehaviourSettings(**{k: v for k, v in values.items() if fields[k][0] is BehaviourSettings}))


def _success(test) -> float:
    return sum(a.outcome in SUCCESS_OUTCOMES for a in test) / len(test)


_PIMS = {}      # one image module per process and map, trained once (a sweep through the View Classifier)


def _perception(spec: SweepSpec):
    """What the runs of ``spec`` see by: None (the oracle view) or the View Classifier of a PIM of seed 0."""
    if spec.view == "oracle":
        return None
    if spec.map not in _PIMS:
        _PIMS[spec.map] = train_pim(spec.map, seed=0)
    return PIMPerception(_PIMS[spec.map], region="truth", view="cameras")


def _curve_run(spec: SweepSpec, b: Behaviour, seed: int, learning, settings, perceive) -> tuple:
    """A run that is tested along the way: (learner, the last test, the extra columns).

    After each budget the greedy table is tested on ``spec.tests`` fresh scenarios (their own stream,
    [seed, 1000, budget]); with spec.keep, every 1,000 decisions and at every budget it is validated on
    spec.keep scenarios ([seed, 17, decisions], as train_behaviour's keep_best) and the best table (the
    later on a tie) is kept, then tested on the final test's scenarios. Learning is not disturbed:
    the tests draw from their own generators.
    """
    learner = BehaviourLearner(spec.map, b, perceive, learning, settings, seed=seed)
    stops = sorted(set(spec.budgets or (spec.iterations,))
                   | (set(range(1000, spec.iterations + 1, 1000)) if spec.keep else set()))
    extra, kept, test = {"view": spec.view}, None, None
    last = stops[-1]
    for stop in stops:
        if learner.iterations < stop:
            learner.learn(stop - learner.iterations)
        if stop in spec.budgets or stop == last:
            test = learner.test(spec.tests, seed=[seed, 1000, stop])
            if stop in spec.budgets:
                extra[f"success_{stop}"] = _success(test)
        if spec.keep:
            score = learner.success_rate(spec.keep, seed=[seed, 17, stop])
            if kept is None or score >= kept[1]:
                kept = (learner.q.copy(), score, learner.iterations)
    if spec.keep:
        final_q, learner.q = learner.q, kept[0]
        extra.update(kept_success=_success(learner.test(spec.tests, seed=[seed, 1000, last])),
                     kept_validation=kept[1], kept_at=kept[2])
        learner.q = final_q
    return learner, test, extra


def metric_value(row: dict, metric: str) -> float:
    """A row's measure ``metric`` (a key of SWEEP_METRICS) as a float; a run that never learned counts all
    its activations as its learned_after, as `navmem ablate` does."""
    if metric == "learned_after" and row["learned_after"] is None:
        return float(row["activations"])
    return float(row[metric])


def _row_key(row: dict, axes: tuple) -> tuple:
    """What tells one run from another in a sweep's file: behaviour, setting values, seed."""
    return (row["behaviour"], tuple(row[a] for a in axes), row["seed"])


# -- the results file: one row a line, appended as runs finish -----------------


def _sweep_types(spec: SweepSpec) -> dict:
    fields = sweep_fields()
    extra = {c: float for c in spec.extra_columns}
    extra.update(view=str, kept_at=int)
    return {**_ROW_TYPES, **{a: fields[a][1] for a in spec.axes}, **extra}


def _cell(value) -> str:
    """A CSV cell: floats as repr (exact when read back), booleans as true/false, None empty."""
    if value is None:
        return ""
    return ("true" if value else "false") if isinstance(value, bool) else repr(value) if isinstance(value, float) \
        else str(value)


def _row_line(row: dict, columns: tuple, fmt: str) -> str:
    """One row as one line of the file, newline included."""
    if fmt == ".jsonl":
        return json.dumps({c: row[c] for c in columns}) + "\n"
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow([_cell(row[c]) for c in columns])
    return out.getvalue()


def _read_row(line: str, columns: tuple, types: dict, fmt: str, where: str) -> dict:
    """A row back from one line of the file, every value of the type it was written with."""
    try:
        if fmt == ".jsonl":
            raw = json.loads(line)
            if not isinstance(raw, dict) or set(raw) != set(columns):
                raise ValueError(f"its keys are not this sweep's ({', '.join(columns)})")
        else:
            cells = next(csv.reader([line]))
            if len(cells) != len(columns):
                raise ValueError(f"it has {len(cells)} cells, the header {len(columns)}")
            raw = dict(zip(columns, cells))
        row = {}
        for c in columns:
            v, kind = raw[c], types[c]
            if c == "learned_after" and v in ("", None):
                row[c] = None
            elif isinstance(v, str) and kind is not str:
                row[c] = _setting_value(c, v, kind)
            elif kind is float and isinstance(v, int) and not isinstance(v, bool):
                row[c] = float(v)
            elif type(v) is kind:
                row[c] = v
            else:
                raise ValueError(f"{c} = {v!r} is not {kind.__name__}")
    except RecursionError:
        raise NavmemError(f"{where}: cannot read this row (it nests too deeply); is the file damaged?") from None
    except (ValueError, NavmemError, csv.Error) as err:
        raise NavmemError(f"{where}: cannot read this row ({one_line(err)}); is the file damaged?") from None
    for c in columns:
        test, expected = _ROW_RANGES.get(c.split("_")[0] if c.startswith("success_") else c, (None, None))
        if test is not None and not test(row[c], row):
            raise NavmemError(f"{where}: column {c} = {row[c]!r} is out of its range: it must be {expected}; the "
                              "file is damaged: delete this line (its run is then done again) or write to another file")
    return row


def _fraction(v, row) -> bool:
    return isinstance(v, float) and 0.0 <= v <= 1.0


def _count(v, row) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2 ** 63


_ROW_RANGES = {
    "success": (_fraction, "a fraction from 0 to 1"), "kept_success": (_fraction, "a fraction from 0 to 1"),
    "kept_validation": (_fraction, "a fraction from 0 to 1"), "seed": (_count, "a whole number >= 0"),
    "activations": (lambda v, row: _count(v, row) and v >= 1, "a whole number >= 1"),
    "kept_at": (_count, "a whole number >= 0"),
    "learned_after": (lambda v, row: v is None or (_count(v, row) and 1 <= v <= row["activations"]),
                      "empty (never learned) or a whole number from 1 to the row's activations"),
    "test_reward": (lambda v, row: abs(v) <= 1e12, "a finite number, at most 1e12 in size"),
    "test_contacts": (lambda v, row: 0 <= v <= 1e6, "a number from 0 to 1e6 (contacts an activation)"),
    "seconds": (lambda v, row: 0 <= v <= 1e7, "a number of seconds from 0 to 1e7"),
    "behaviour": (lambda v, row: v in behaviour_registry().behaviours, "the name of a behaviour navmem knows"),
    **{name: ((lambda v, row, cls=cls, name=name: _fits(cls, name, v)), f"a value {cls.__name__} takes")
       for name, (cls, _) in sweep_fields().items()}}
"""What every column of a sweep's row must hold: name (success_B: success) -> (test(value, row), in words)."""


def _fits(cls, name: str, value) -> bool:
    """Does settings class ``cls`` take ``value`` for its field ``name``?"""
    try:
        cls(**{name: value})
    except NavmemError:
        return False
    return True


def _columns_of(line: str, fmt: str):
    """The columns the first line of a file states: a CSV header, the keys of a JSON object (or None)."""
    try:
        if fmt == ".csv":
            return tuple(next(csv.reader([line]), []))
        row = json.loads(line)
    except (ValueError, RecursionError, csv.Error):
        return None
    return tuple(row) if isinstance(row, dict) else None


def _read_sweep_file(path: Path, spec: SweepSpec, say) -> tuple:
    """The rows already in a sweep's file and where its last complete line ends [bytes].

    A last line without its newline is a row cut off mid-write (the sweep was
    killed): it is dropped, and its run is done again. A row of another
    experiment, map or budget, or a header with other columns, is an error:
    a file never mixes two sweeps.
    """
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    fmt, columns, types = path.suffix.lower(), spec.columns, _sweep_types(spec)
    if end == 0:                                 # no whole line: our own first line cut short, or not ours
        start = (_row_line(dict(zip(columns, columns)), columns, fmt) if fmt == ".csv" else '{"experiment": ')
        if not (start.encode().startswith(data) or data.startswith(start.encode())):
            raise NavmemError(f"{path} is not a navmem sweep file: write to another file")
    if end < len(data):
        say(f"{path}: dropped a truncated last line (the sweep was stopped mid-write); its run is done again")
    try:
        lines = data[:end].decode("utf-8").split("\n")[:-1]
    except UnicodeDecodeError:
        raise NavmemError(f"{path} is not a navmem sweep file (not UTF-8 text)") from None
    stated = _columns_of(lines[0], fmt) if lines else columns      # the header, or the first row's keys
    if stated is None and fmt == ".csv":
        raise NavmemError(f"{path}, line 1: its header cannot be read as CSV (a cell past csv's field limit?): "
                          "write to another file")
    if stated is not None and (stated != columns if fmt == ".csv" else set(stated) != set(columns)):
        raise NavmemError(f"{path} holds a sweep with the columns {','.join(stated)}; this one writes "
                          f"{','.join(columns)}: write to another file")
    first = 2 if fmt == ".csv" else 1
    rows, want = {}, {c: getattr(spec, c) for c in _ROW_SPEC}
    want["map"] = load_map(spec.map).name
    want["view"] = spec.view
    for n, line in enumerate(lines[first - 1:], start=first):
        if not line.strip():
            continue
        row = _read_row(line, columns, types, fmt, f"{path}, line {n}")
        for c in _ROW_SPEC + ("view",):
            if row[c] != want[c]:
                raise NavmemError(f"{path}, line {n}: a run of {c} {row[c]!r}, and this sweep's {c} is {want[c]!r}: "
                                  "write to another file")
        key = _row_key(row, spec.axes)
        if key in rows:
            raise NavmemError(f"{path}, line {n}: the run of {key[0]}, {dict(zip(spec.axes, key[1]))}, seed "
                              f"{key[2]} is in the file twice (two sweeps writing at once?)")
        rows[key] = row
    return rows, end, end < len(data)


def _open_sweep_file(path: Path, spec: SweepSpec, keys: list, say) -> tuple:
    """(file open to append, rows it holds of the runs ``keys``, whether a truncated line was dropped)."""
    done, dropped = {}, False
    if path.exists() and path.stat().st_size:
        found, end, dropped = _read_sweep_file(path, spec, say)
        wanted = set(keys)
        done = {k: row for k, row in found.items() if k in wanted}
        if len(found) > len(done):
            say(f"{path} also holds {len(found) - len(done)} runs this sweep does not ask for (kept)")
        if done:
            say(f"resuming from {len(done)} runs found in {path}")
        os.truncate(path, end)                   # without the truncated line, if any
    f = open(path, "a", newline="", encoding="utf-8")
    if f.tell() == 0 and path.suffix.lower() == ".csv":
        f.write(_row_line(dict(zip(spec.columns, spec.columns)), spec.columns, ".csv"))
        f.flush()
    return f, done, dropped


def check_sweep_output(output) -> Path:
    """The file ``output`` a sweep writes its rows to, checked before any run: a .csv or .jsonl file
    (SWEEP_FORMATS) in a folder that exists and can be written; an error says what would be right."""
    path = Path(output)
    if path.suffix.lower() not in SWEEP_FORMATS:
        hint = " (.jsonl: one JSON object a line, so that rows can be appended)" if path.suffix.lower() == ".json" \
            else ""
        raise NavmemError(f"-o {output}: a sweep writes {' or '.join(SWEEP_FORMATS)} files{hint}")
    return check_writable(path)


# -- running: through any concurrent.futures executor --------------------------


def _worker_start(parent: int) -> None:
    """A worker process's first act: leave Ctrl-C to the sweep, which stops handing out runs, and
    watch the parent: if it dies (even by kill -9, which no clean-up outlives), exit within a second."""
    import signal
    import threading
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, name="navmem-parent-watch", daemon=True).start()


@contextlib.contextmanager
def _interrupts_ignored():
    """Ctrl-C held back while worker processes start, then delivered: a worker starts with SIGINT
    blocked (the mask is inherited), so a Ctrl-C that comes while it is still importing cannot print
    its traceback, and the sweep gets the same Ctrl-C as soon as the workers have started (it is never
    lost). Where signals cannot be blocked (Windows), SIGINT is ignored meanwhile instead. Only the
    main thread can change a signal's handling; elsewhere this does nothing."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})   # a Ctrl-C held back arrives now
        return
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


def _stop_pool(pool) -> None:
    """Stop a local pool at once (an error or Ctrl-C): cancel what has not started, end the workers.

    A worker stopped mid-run loses only that run: every file a run keeps is written whole or not at all.
    """
    pool.shutdown(wait=False, cancel_futures=True)
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()


def local_executor(workers: int):
    """A pool of ``workers`` local processes, started fresh ("spawn") the same on every system."""
    import multiprocessing
    check_range("sweep", "workers", workers, 1, 1024, integer=True)
    with _interrupts_ignored():              # the pool's helper process starts here, its workers at the first submit
        return concurrent.futures.ProcessPoolExecutor(max_workers=workers, initializer=_worker_start,
                                                      initargs=(os.getpid(),),
                                                      mp_context=multiprocessing.get_context("spawn"))


def default_workers() -> int:
    """The number of local worker processes a sweep or reproduce uses by default: one a core this
    process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _distributed():
    try:
        import distributed
    except ImportError:
        raise NavmemError("sweeps on a Dask cluster need the optional extra: "
                          "pip install 'navmem[dask]' (or pip install 'dask[distributed]')") from None
    return distributed


SCHEDULER_PROTOCOLS = ("tcp", "tls", "ws", "wss")
"""The protocols a Dask scheduler's address may name."""


def check_scheduler(address) -> str:
    """A Dask scheduler's address, PROTOCOL://HOST:PORT, checked before any work (and before a client
    exists that would take 20 s to give up on a malformed one)."""
    from urllib.parse import urlsplit
    try:
        parts = urlsplit(str(address))
        port = parts.port
    except ValueError:
        parts, port = None, None
    if (parts is None or parts.scheme not in SCHEDULER_PROTOCOLS or not parts.hostname or not port
            or parts.path not in ("", "/") or parts.query or parts.fragment):
        raise NavmemError(f"the scheduler address {str(address)!r} is not one: give PROTOCOL://HOST:PORT with "
                          "PROTOCOL one of " + ", ".join(SCHEDULER_PROTOCOLS) + ", e.g. tcp://127.0.0.1:8786")
    return str(address)


@contextlib.contextmanager
def dask_executor(address: str, timeout: float = 5.0):
    """(executor, workers): a concurrent.futures executor on the Dask cluster whose scheduler is
    at ``address`` ('tcp://HOST:PORT'), and its number of workers; the client closes after the block.

    >>> with dask_executor("tcp://127.0.0.1:8786") as (executor, n):
    ...     result = sweep(SweepSpec("memory", seeds=20), "memory.csv", executor=executor)
    """
    check_scheduler(address)
    distributed = _distributed()
    try:
        client = distributed.Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise NavmemError(f"cannot reach the Dask scheduler at {address}: {err}") from None
    try:
        # pure=False: every run is its own task, never merged with another that looks the same
        yield client.get_executor(pure=False), len(client.nthreads())
    finally:
        client.close()


@contextlib.contextmanager
def _sweep_executor(workers, scheduler, executor):
    """(executor or None for this process, what it is): the one given, a Dask cluster's or a local pool."""
    if executor is not None:
        yield executor, f"the executor given ({type(executor).__name__})"
    elif scheduler is not None:
        with dask_executor(scheduler) as (ex, n):
            yield ex, f"the Dask cluster at {scheduler} ({n} workers)"
    elif workers == 0:
        yield None, "this process"
    else:
        n = default_workers() if workers is None else workers
        pool = local_executor(n)
        try:
            yield pool, f"{n} local process{'es' if n > 1 else ''}"
        except BaseException:
            _stop_pool(pool)
            raise
        pool.shutdown()


def _as_completed(executor, calls: list, died: str):
    """(index, result) of each of ``calls`` [(function, args), ...] as it finishes on ``executor``;
    the calls not started yet are cancelled if we stop. ``died``: what to tell if a worker dies."""
    with _interrupts_ignored():              # a local pool starts its worker processes at the first submit
        futures = {executor.submit(f, *args): k for k, (f, args) in enumerate(calls)}
    try:
        for future in concurrent.futures.as_completed(futures):
            try:
                result = future.result()
            except concurrent.futures.BrokenExecutor:
                raise NavmemError(f"a worker process died: {died}") from None
            except ModuleNotFoundError as err:
                if err.name != "navmem":
                    raise
                raise NavmemError("the workers cannot import navmem: install the same navmem on them") from None
            yield futures[future], result
    finally:
        for future in futures:
            future.cancel()


def run_calls(calls: list, workers: int, done=None) -> list:
    """The results of ``calls`` [(function, args), ...], in order: in this process (workers = 1) or in
    a pool of worker processes. ``done(index, result)`` as each finishes. The same, bit for bit, either way."""
    if workers <= 1 or len(calls) <= 1:
        out = []
        for k, (f, args) in enumerate(calls):
            out.append(f(*args))
            if done:
                done(k, out[-1])
        return out
    out = [None] * len(calls)
    died = ("in a script, call this under `if __name__ == \"__main__\":` (the workers import the script "
            "again), or pass workers=1")
    with _sweep_executor(min(workers, len(calls)), None, None) as (pool, _):   # an error or Ctrl-C: stops it
        for k, result in _as_completed(pool, calls, died):
            out[k] = result
            if done:
                done(k, result)
    return out


def _rows_as_completed(executor, spec: SweepSpec, runs: list):
    """The row of every run as it finishes: one after the other in this process (executor None),
    or all submitted to the executor at once; runs not yet started are cancelled if we stop.

    Each task carries its Behaviour (a few constants), so that the workers need not find the plugins.
    """
    registry = behaviour_registry()
    runs = [(setting, registry[name], seed) for setting, name, seed in runs]
    if executor is None:
        for run in runs:
            yield sweep_run(spec, *run)
        return
    died = ("out of memory, or a script that starts a sweep without `if __name__ == '__main__':`; "
            "the rows so far are kept: run the sweep again to resume")
    for _, row in _as_completed(executor, [(sweep_run, (spec, *run)) for run in runs], died):
        yield row


class SweepResult(NamedTuple):
    """What sweep() returns: the spec, a row for every run (in spec.runs() order), and how it went."""

    spec: SweepSpec
    rows: list
    resumed: int
    """Rows found in the output file from an earlier, interrupted sweep."""
    ran: int
    """Runs done by this call."""
    dropped: bool
    """Whether the file ended in a truncated line, dropped and run again."""
    where: str
    """Where the runs ran (this process, local processes, a Dask cluster)."""
    seconds: float

    def __repr__(self):
        dropped = ", a truncated line dropped" if self.dropped else ""
        return (f"SweepResult({len(self.rows)} rows of {self.spec!r}: {self.resumed} resumed, {self.ran} run on "
                f"{self.where}{dropped}, {self.seconds:.1f} s)")


def sweep(spec: SweepSpec, output=None, *, workers: int | None = None, scheduler: str | None = None,
          executor=None, progress=None) -> SweepResult:
    """Run every run of ``spec`` that ``output`` does not hold yet; return all their rows.

    Runs go to ``executor`` (any concurrent.futures executor, left open), or to
    the Dask cluster at ``scheduler`` ('tcp://HOST:PORT', optional extra dask),
    or to a pool of ``workers`` local processes (None: one a core; 0: one
    after the other in this process). Each row is appended to ``output`` (.csv
    or .jsonl) and flushed as it arrives; run again with the same file, an
    interrupted sweep skips the runs it holds and does the rest.
    """
    t0 = time.perf_counter()
    say = progress or (lambda message: None)
    if sum(x is not None for x in (workers, scheduler, executor)) > 1:
        raise NavmemError("sweep: give one of workers, scheduler and executor")
    if workers is not None:
        check_range("sweep", "workers", workers, 0, 1024, integer=True)
    runs, axes = spec.runs(), spec.axes
    keys = [_row_key({"behaviour": b, **dict(s), "seed": seed}, axes) for s, b, seed in runs]
    path = None if output is None else check_sweep_output(output)
    f, done, dropped = (None, {}, False) if path is None else _open_sweep_file(path, spec, keys, say)
    todo = [run for run, k in zip(runs, keys) if k not in done]
    where = "nowhere (all done)"
    try:
        if todo:
            with _sweep_executor(workers, scheduler, executor) as (ex, where):
                say(f"{len(todo)} of {len(runs)} runs to do, on {where}")
                rows = _rows_as_completed(ex, spec, todo)
                bar = progress_bar(progress, len(todo), f"{spec.experiment} sweep", "run")
                try:
                    for row in rows:
                        if f is not None:
                            f.write(_row_line(row, spec.columns, path.suffix.lower()))
                            f.flush()
                        done[_row_key(row, axes)] = row
                        setting = ", ".join(f"{a}={row[a]}" for a in axes)
                        bar.step(f"{row['behaviour']} {setting} seed {row['seed']}: success "
                                 f"{row['success']:.2f}, learned after {row['learned_after'] or 'never'} "
                                 f"({row['seconds']:.1f} s)")
                finally:
                    bar.close()
                    rows.close()
    finally:
        if f is not None:
            f.close()
    return SweepResult(spec, [done[k] for k in keys], len(runs) - len(todo), len(todo), dropped, where,
                       time.perf_counter() - t0)


def saved_rows(spec: SweepSpec, path) -> SweepResult | None:
    """The rows of ``spec`` already in its file ``path`` (None if there are none), without running any:
    a SweepResult of the runs done so far, in the spec's order (a setting may have fewer seeds)."""
    path = Path(path)
    if not path.is_file() or not path.stat().st_size:
        return None
    found, _, dropped = _read_sweep_file(path, spec, lambda message: None)
    keys = [_row_key({"behaviour": b, **dict(s), "seed": seed}, spec.axes) for s, b, seed in spec.runs()]
    rows = [found[k] for k in keys if k in found]
    return SweepResult(spec, rows, len(rows), 0, dropped, "nowhere (the rows saved)", 0.0) if rows else None


# -- the aggregate: mean and 95% interval over seeds ---------------------------


SWEEP_INTERVALS = {"success": "bootstrap"}
"""The interval of a metric's mean over seeds: a seeded percentile bootstrap over seeds for a rate (it
stays inside [0, 1]); Student's t for the others (counts, rewards)."""


def sweep_table(result: SweepResult, metric: str | None = None) -> list:
    """The aggregate over seeds: a dict per behaviour and setting, in the sweep's order, with the
    setting, n, mean, sd, the 95% interval (low, high: a bootstrap over seeds for success, Student's t
    for the other metrics; see SWEEP_INTERVALS) and the values of the seeds."""
    metric = metric or result.spec.metric
    check_choice("sweep_table", "metric", metric, tuple(SWEEP_METRICS))
    groups = {}
    for row in result.rows:
        setting = tuple((a, row[a]) for a in result.spec.axes)
        groups.setdefault((row["behaviour"], setting), []).append(metric_value(row, metric))
    table = []
    for (behaviour, setting), values in groups.items():
        mean, sd, low, high = mean_interval(values)
        if SWEEP_INTERVALS.get(metric) == "bootstrap" and len(values) > 1:
            low, high = bootstrap_interval(values)
        table.append({"behaviour": behaviour, "setting": dict(setting), "n": len(values), "mean": mean, "sd": sd,
                      "low": low, "high": high, "values": values})
    return table


def format_sweep_table(result: SweepResult, metric: str | None = None) -> str:
    """The aggregate as plain-text lines, as `navmem sweep` prints it."""
    metric = metric or result.spec.metric
    table, axes = sweep_table(result, metric), result.spec.axes
    width = max([9] + [len(r["behaviour"]) for r in table])
    cols = [max([len(a)] + [len(str(r["setting"][a])) for r in table]) for a in axes]
    num = lambda v: "-" if math.isnan(v) else f"{v:.3g}"
    how = "bootstrap over seeds" if SWEEP_INTERVALS.get(metric) == "bootstrap" else "Student's t"
    lines = [f"{result.spec.experiment}: {SWEEP_METRICS[metric]}; mean over seeds, 95% interval ({how})",
             f"{'behaviour':{width}s} " + " ".join(f"{a:>{w}s}" for a, w in zip(axes, cols))
             + f" {'n':>4s} {'mean':>8s} {'sd':>8s}  95% interval"]
    for r in table:
        interval = "-" if math.isnan(r["low"]) else f"[{num(r['low'])}, {num(r['high'])}]"
        lines.append(f"{r['behaviour']:{width}s} " + " ".join(f"{str(r['setting'][a]):>{w}s}" for a, w in
                                                              zip(axes, cols))
                     + f" {r['n']:4d} {num(r['mean']):>8s} {num(r['sd']):>8s}  {interval}")
    return "\n".join(lines)


# -- Dask: the same sweeps on a cluster ----------------------------------------
# dask.distributed is an optional extra too (pip install "navmem[dask]"),
# imported only when a sweep is given a scheduler. A Client's get_executor() is
# a concurrent.futures executor, so a sweep on a cluster submits the very tasks
# a local pool gets. The workers need the same navmem installed (and any map
# file the sweep names, at the same path).
