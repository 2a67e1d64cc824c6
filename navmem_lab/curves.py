"""navmem_lab.curves: learning curves over seeds, their intervals, and the effects of a setting.

The measure of how fast a behaviour learns is its learning curve: the greedy test success
(exploration off, fresh scenarios) after 250, 500, 1,000, 2,000, 4,000 and 10,000 decisions,
over many seeds (a sweep with SweepSpec.budgets). curve_table() aggregates it: the mean over
seeds at every budget with a seeded percentile bootstrap interval over seeds (it stays inside
[0, 1]), the area under the curve, the decisions the mean curve needs to reach 90%, and
learned_after as a secondary figure. curve_effects() compares every setting with a baseline
(plain Q-learning) seed by seed. The intervals come from navmem_lab.stats. learning_report()
writes all of it, with the band plot, to a folder; learning_curves() runs the learning experiments
and writes it (`navmem curves`). upper_level_curve() and upper_level_curves() do the same for the
upper level, with the bundled robot's tables (`navmem curves --upper`).

Uses from navmem.py: REWARD_SET_NAMES (7. Behaviours), NavmemError and its range checks, Map and load_map
(1. Map), PIMPerception, Coordinator and CoordinatorSettings (8. Coordinator); from the lab: the
sweeps, the model files (bundled_robot, load_robot), stats.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navmem import (
    REWARD_SET_NAMES,
    Coordinator,
    CoordinatorSettings,
    Map,
    NavmemError,
    PIMPerception,
    check_choice,
    check_range,
    load_map,
)
from navmem_lab.model_files import atomic_write, bundled_robot, load_robot
from navmem_lab.stats import bootstrap_interval, wilson_interval
from navmem_lab.sweeps import SWEEP_VIEWS, SweepResult, SweepSpec, metric_value, saved_rows, sweep, sweep_fields

CURVE_BUDGETS = (125, 250, 500, 1000, 2000, 4000, 10000)
"""The budgets of a learning curve [decisions]: 250 to 10,000, and 125 so that a setting
that halves what plain Q-learning needs at 250 can show it."""
LEVEL = 0.9
"""The success a curve must reach: "90% greedy success"."""


def curve_auc(budgets: Sequence[int], rates: Sequence[float]) -> float:
    """The area under a learning curve on a log scale of decisions, divided by its width:

        AUC = Σ_k (log b_{k+1} - log b_k) (r_k + r_{k+1}) / 2  /  (log b_last - log b_first)

    (the trapezoid rule). 1 = right at every budget; a curve that doubles its speed gains as much at
    250 decisions as at 4,000."""
    x, y = np.log(np.asarray(budgets, dtype=float)), np.asarray(rates, dtype=float)
    if x.size < 2 or x.size != y.size:
        raise NavmemError("curve_auc: give at least two budgets, and one rate for each")
    return float(np.sum(np.diff(x) * (y[1:] + y[:-1]) / 2) / (x[-1] - x[0]))


def decisions_to(budgets: Sequence[int], rates: Sequence[float], level: float = LEVEL) -> float:
    """The first budget at which the curve reaches ``level`` and stays there at every later budget
    (inf if it never does): a table that reaches 90% and drops again has not learned."""
    reached = math.inf
    for b, r in zip(reversed(list(budgets)), reversed(list(rates))):
        if r < level:
            break
        reached = b
    return float(reached)


def _setting_of(row: dict, axes: tuple) -> tuple:
    return tuple((a, row[a]) for a in axes)


def _groups(result: SweepResult) -> dict:
    """{(behaviour, setting): rows sorted by seed}, in the sweep's order."""
    groups = {}
    for row in result.rows:
        groups.setdefault((row["behaviour"], _setting_of(row, result.spec.axes)), []).append(row)
    return {k: sorted(v, key=lambda r: r["seed"]) for k, v in groups.items()}


def _curves(rows: list, budgets: tuple) -> np.ndarray:
    return np.array([[r[f"success_{b}"] for b in budgets] for r in rows], dtype=float)


def _mean_curve_reach(curves: np.ndarray, budgets: tuple) -> float:
    return decisions_to(budgets, curves.mean(axis=0))


def curve_table(result: SweepResult, seed: int = 0, resamples: int = 2000) -> list:
    """The learning curves of a sweep with budgets, aggregated over seeds: a dict per behaviour and
    setting with n (seeds), the mean success at every budget and its bootstrap interval (over seeds,
    seeded), the AUC (mean and interval), ``reach``: the decisions the mean curve needs to reach 90%
    for good (with the interval of the same over bootstrap resamples of the seeds), learned_after
    (mean, secondary), and with keep_best the final and the kept table's success (pooled over seeds'
    tests, Wilson interval) and the kept tables' validation score."""
    spec = result.spec
    if not spec.budgets:
        raise NavmemError("curve_table: the sweep has no budgets (SweepSpec.budgets): it measured no curve")
    budgets, table = spec.budgets, []
    for (behaviour, setting), rows in _groups(result).items():
        curves = _curves(rows, budgets)
        auc = [curve_auc(budgets, c) for c in curves]
        pick = np.random.default_rng(seed).integers(len(rows), size=(resamples, len(rows)))
        reach = np.array([_mean_curve_reach(curves[k], budgets) for k in pick])
        entry = {"behaviour": behaviour, "setting": dict(setting), "n": len(rows), "budgets": budgets,
                 "mean": curves.mean(axis=0).tolist(),
                 "interval": [bootstrap_interval(curves[:, j], seed, resamples) for j in range(len(budgets))],
                 "auc": float(np.mean(auc)), "auc_interval": bootstrap_interval(auc, seed, resamples),
                 "reach": _mean_curve_reach(curves, budgets),
                 "reach_interval": (float(np.quantile(reach, 0.025, method="inverted_cdf")),
                                    float(np.quantile(reach, 0.975, method="inverted_cdf"))),
                 "learned_after": float(np.mean([metric_value(r, "learned_after") for r in rows])),
                 "seeds": [r["seed"] for r in rows], "curves": curves.tolist(), "aucs": auc}
        if spec.keep:
            n = spec.tests * len(rows)
            final = round(sum(r["success"] for r in rows) * spec.tests)
            kept = round(sum(r["kept_success"] for r in rows) * spec.tests)
            entry.update(final=final / n, final_interval=wilson_interval(final, n), kept=kept / n,
                         kept_interval=wilson_interval(kept, n),
                         kept_validation=float(np.mean([r["kept_validation"] for r in rows])),
                         kept_at=float(np.median([r["kept_at"] for r in rows])))
        table.append(entry)
    return table


def _baseline_of(setting: dict, baseline: dict) -> dict:
    out = dict(setting)
    out.update({k: v for k, v in baseline.items() if k in setting})
    return out


def curve_effects(table: list, baseline: dict, seed: int = 0, resamples: int = 2000) -> list:
    """Every setting against its baseline (the same setting with the ``baseline`` values, e.g.
    {"planning_steps": 0}), seed by seed (the same seeds: a paired bootstrap): the difference of AUC
    and of success at every budget with their intervals, and the ratio of the decisions the mean
    curves need to reach 90% (setting / baseline) with its interval, a curve that never reaches it
    counting as reaching it at twice the last budget (censored; then ``halves`` needs the setting to
    reach it by half the last budget). ``halves``: that ratio <= 1/2,
    the goal of the Dyna claim; ``surely`` when the interval's upper end is <= 1/2 too."""
    index = {(e["behaviour"], tuple(sorted(e["setting"].items()))): e for e in table}
    out = []
    for e in table:
        base_setting = _baseline_of(e["setting"], baseline)
        if base_setting == e["setting"]:
            continue
        base = index.get((e["behaviour"], tuple(sorted(base_setting.items()))))
        if base is None:
            continue
        common = sorted(set(e["seeds"]) & set(base["seeds"]))
        a = np.array([e["curves"][e["seeds"].index(s)] for s in common])
        b = np.array([base["curves"][base["seeds"].index(s)] for s in common])
        budgets = e["budgets"]
        d_auc = [curve_auc(budgets, x) - curve_auc(budgets, y) for x, y in zip(a, b)]
        pick = np.random.default_rng(seed).integers(len(common), size=(resamples, len(common)))
        censor = 2.0 * budgets[-1]              # "never" (within the budgets) counts as twice the last budget
        reach = lambda x, budgets=budgets, censor=censor: min(_mean_curve_reach(x, budgets), censor)
        ratios = np.array([reach(a[k]) / reach(b[k]) for k in pick])
        ratio = reach(a) / reach(b)
        high = float(np.quantile(ratios, 0.975, method="inverted_cdf"))
        out.append({"behaviour": e["behaviour"], "setting": e["setting"], "baseline": base_setting, "n": len(common),
                    "budgets": budgets,
                    "d_auc": float(np.mean(d_auc)), "d_auc_interval": bootstrap_interval(d_auc, seed, resamples),
                    "d_success": (a - b).mean(axis=0).tolist(),
                    "d_success_interval": [bootstrap_interval(a[:, j] - b[:, j], seed, resamples)
                                           for j in range(len(budgets))],
                    "reach": e["reach"], "baseline_reach": base["reach"], "ratio": ratio,
                    "ratio_interval": (float(np.quantile(ratios, 0.025, method="inverted_cdf")), high),
                    # a baseline that never gets there within the budgets is censored: halving it is shown
                    # only when the setting gets there by half the last budget
                    "halves": ratio <= 0.5 and (math.isfinite(base["reach"]) or e["reach"] <= budgets[-1] / 2),
                    "surely": high <= 0.5 and (math.isfinite(base["reach"]) or e["reach"] <= budgets[-1] / 2)})
    return out


def _num(v: float, digits: int = 2) -> str:
    return "never" if math.isinf(v) else f"{int(v)}" if float(v).is_integer() and abs(v) >= 1 else f"{v:.{digits}f}"


def _setting_text(setting: dict) -> str:
    return ", ".join(f"{k}={REWARD_SET_NAMES.get(v, v) if k == 'rewards' else v}" for k, v in setting.items())


def _delta(effect: dict, at: dict, b: int) -> str:
    if b not in at:
        return "-"
    k = at[b]
    lo, hi = effect["d_success_interval"][k]
    return f"{effect['d_success'][k]:+.2f} [{lo:+.2f}, {hi:+.2f}]"


def _short(setting: dict) -> dict:
    """A setting without the fields at their defaults (the reward set and planning steps always shown)."""
    fields = sweep_fields()
    return {k: v for k, v in setting.items()
            if k in ("rewards", "planning_steps") or k not in fields or getattr(fields[k][0](), k) != v}


def format_effects(effects: list) -> str:
    """The effects of curve_effects as a Markdown table."""
    lines = ["Effects against the baseline, seed by seed (paired bootstrap over seeds): the AUC difference, "
             "the success difference at 500 and 2,000 decisions, and the ratio of the decisions the mean "
             "curves need to reach 90% for good (setting / baseline; the goal is <= 0.5).", "",
             "| behaviour | setting | against | ΔAUC | Δ at 500 | Δ at 2000 | decisions to 90% | ratio | halves? |",
             "|---|---|---|---|---|---|---|---|---|"]
    for f in effects:
        at = {b: k for k, b in enumerate(f["budgets"])}
        lo, hi = f["ratio_interval"]
        verdict = "yes, surely" if f["surely"] else "yes (interval reaches above 0.5)" if f["halves"] else "no"
        against = _setting_text({k: v for k, v in f["baseline"].items() if f["setting"].get(k) != v})
        lines.append(f"| {f['behaviour']} | {_setting_text(_short(f['setting']))} | {against} | "
                     f"{f['d_auc']:+.3f} [{f['d_auc_interval'][0]:+.3f}, {f['d_auc_interval'][1]:+.3f}] | "
                     f"{_delta(f, at, 500)} | {_delta(f, at, 2000)} | {_num(f['reach'])} vs "
                     f"{_num(f['baseline_reach'])} | {_num(f['ratio'])} [{_num(lo)}, {_num(hi)}] | {verdict} |")
    return "\n".join(lines)


def format_curve_table(result: SweepResult, table: list) -> str:
    """The curves and (with keep_best) final against kept, as Markdown."""
    spec, budgets = result.spec, result.spec.budgets
    lines = [f"Greedy test success (exploration off, {spec.tests} fresh test scenarios a budget), mean over "
             f"seeds with a 95% percentile bootstrap interval over seeds (2,000 resamples, seeded); AUC on a log "
             f"scale of decisions; 'reaches 90%': the first budget from which the mean curve stays >= 90%.", "",
             "| behaviour | setting | seeds | " + " | ".join(str(b) for b in budgets)
             + " | AUC | reaches 90% | learned_after (secondary) |",
             "|---|---|---|" + "---|" * len(budgets) + "---|---|---|"]
    for e in table:
        cells = [f"{m:.2f} [{lo:.2f}, {hi:.2f}]" for m, (lo, hi) in zip(e["mean"], e["interval"])]
        lo, hi = e["reach_interval"]
        lines.append(f"| {e['behaviour']} | {_setting_text(e['setting'])} | {e['n']} | " + " | ".join(cells)
                     + f" | {e['auc']:.3f} [{e['auc_interval'][0]:.3f}, {e['auc_interval'][1]:.3f}] | "
                     f"{_num(e['reach'])} [{_num(lo)}, {_num(hi)}] | {e['learned_after']:.1f} |")
    if spec.keep:
        lines += ["", f"Final unselected table against the kept one (keep_best: the best of the tables every "
                  f"1,000 decisions on {spec.keep} validation scenarios), both on the same fresh test scenarios "
                  f"after {spec.iterations} decisions; pooled over seeds' tests, Wilson 95% intervals.", "",
                  "| behaviour | setting | final table | kept table | kept table's validation score | kept after "
                  "(median) |", "|---|---|---|---|---|---|"]
        for e in table:
            lines.append(f"| {e['behaviour']} | {_setting_text(e['setting'])} | {e['final']:.3f} "
                         f"[{e['final_interval'][0]:.3f}, {e['final_interval'][1]:.3f}] | {e['kept']:.3f} "
                         f"[{e['kept_interval'][0]:.3f}, {e['kept_interval'][1]:.3f}] | {e['kept_validation']:.3f} | "
                         f"{e['kept_at']:.0f} |")
    return "\n".join(lines)


def _full_setting(setting: dict, keys: Sequence[str]) -> dict:
    """A setting with every one of ``keys``, the defaults of LearningSettings and BehaviourSettings
    for those it does not give (so that the settings of two sweeps compare)."""
    fields = sweep_fields()
    default = lambda k: getattr(fields[k][0](), k) if k in fields else {"view": "oracle"}[k]
    return {k: setting[k] if k in setting else default(k) for k in keys}


def learning_report(results: dict, out_dir, baselines: dict | None = None, command: str = "",
                    seed: int = 0) -> Path:
    """Write the learning-curve report of several sweeps to ``out_dir``: report.md (the header says
    the reward sets, the view, the seeds, the machine's load) and one band plot per sweep
    (curves_NAME.png), then the effects of every setting against its sweep's baseline (``baselines``
    {name: {field: value}}; by default a LEARNING_EXPERIMENTS one's own, else plain Q-learning:
    planning_steps 0, planner dyna), the settings of all the sweeps compared together (so that
    prioritised sweeping is set against the plain Q-learning of the dyna sweep).
    ``results``: {name: SweepResult with budgets}. Returns the report's path."""
    from navmem_lab.plots import close_figures, plot_curves
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise NavmemError(f"{out} is a file: the learning report is written into a folder")
    out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    lines = ["# navmem learning curves", "",
             f"Made {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}" + (f" by `{command}`" if command else "")
             + f"; machine load (1, 5, 15 min) when written: {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} "
             f"on {os.cpu_count()} cores.", ""]
    plain = {"planning_steps": 0, "planner": "dyna"}
    baselines = {name: (baselines or {}).get(name, LEARNING_EXPERIMENTS.get(name, (0, 0, 0, 0, plain))[4])
                 for name in results}
    tables = {name: curve_table(result, seed) for name, result in results.items()}
    if len({result.spec.view for result in results.values()}) > 1:     # the view is then part of a setting
        for name, table in tables.items():
            for e in table:
                e["setting"]["view"] = results[name].spec.view
    keys = list(dict.fromkeys(k for table in tables.values() for e in table for k in e["setting"]))
    keys += [k for b in baselines.values() for k in b if k not in keys]
    full = {name: [{**e, "setting": _full_setting(e["setting"], keys)} for e in table]
            for name, table in tables.items()}
    everything = [e for table in full.values() for e in table]
    effects = []
    for name, table in full.items():
        mine = {(e["behaviour"], tuple(sorted(e["setting"].items()))) for e in table}
        effects += [f for f in curve_effects(everything, baselines[name], seed)
                    if (f["behaviour"], tuple(sorted(f["setting"].items()))) in mine]
    for name, result in results.items():
        spec, table = result.spec, tables[name]
        seconds = sum(r["seconds"] for r in result.rows)
        lines += [f"## {name}", "",
                  f"- {len(result.rows)} runs: {spec!r}",
                  f"- reward set: {spec.reward_set}; learned and tested through {SWEEP_VIEWS[spec.view]}",
                  f"- {seconds / 60:.0f} min of run time in all ({seconds / max(1, len(result.rows)):.1f} s a run, "
                  "under the load above)", "",
                  format_curve_table(result, table), "",
                  f"![{name}](curves_{name}.png)", ""]
        plot_curves(table, out / f"curves_{name}.png", title=f"{name}: greedy success, mean and 95% band")
        if f"{name}-classifier" in results:      # the two views of one experiment in one figure
            both = f"curves_{name}-oracle-and-classifier.png"
            plot_curves(table + tables[f"{name}-classifier"], out / both,
                        title=f"{name}: the oracle view and the View Classifier, mean and 95% band")
            lines += [f"![{name}, both views]({both})", ""]
    close_figures()
    if effects:
        lines += ["## Effects", "", format_effects(effects), ""]
    report = out / "report.md"
    atomic_write(report, lambda f: f.write("\n".join(lines).encode()))
    return report


# -- the learning experiments: the sweeps behind `navmem curves` ----------------

_BOTH = ("cross_corridor", "curve_turn_right")          # one at sight, one blind, as the guide's figures
LEARNING_EXPERIMENTS = {
    "dyna": ("Dyna-Q's planning steps 0, 5, 20 and 50 under both reward sets (0 = plain Q-learning)",
             {"planning_steps": (0, 5, 20, 50), "rewards": ("default", "paper")}, _BOTH, 0,
             {"planning_steps": 0, "planner": "dyna"}),
    "prioritized": ("prioritised sweeping (Moore and Atkeson) with 5, 20 and 50 updates a step, both reward sets",
                    {"planner": ("prioritized",), "planning_steps": (5, 20, 50), "rewards": ("default", "paper")},
                    _BOTH, 0, {"planning_steps": 0, "planner": "dyna"}),
    "settle": ("tables that settle: step size alpha / n(s, a)^κ (κ 0 and 0.8) and exploration e^(-n/scale) "
               "or scale/(scale+n), plain Q-learning; the final table beside keep_best's (20 validation scenarios)",
               {"planning_steps": (0,), "step_size_power": (0.0, 0.8), "exploration": ("exponential", "inverse")},
               ("curve_turn_right",), 20, {"step_size_power": 0.0, "exploration": "exponential"}),
    "random_phase": ("the paper's random phase: random actions until 0, 30% or 60% of the reachable cells are "
                     "non-zero, then the smooth schedule; plain Q-learning under PAPER_REWARDS",
                     {"planning_steps": (0,), "random_phase": (0.0, 0.3, 0.6), "rewards": ("paper",)},
                     ("curve_turn_right",), 0, {"random_phase": 0.0}),
    "views": ("learning through the View Classifier (a PIM of seed 0, trained once and shared by every seed) "
              "beside the oracle view: cross corridor (at sight; a blind behaviour sees no view), Dyna 5, "
              "DEFAULT_REWARDS; two sweeps, NAME.jsonl (oracle) and NAME-classifier.jsonl",
              {"planning_steps": (5,)}, ("cross_corridor",), 0, {"view": "oracle"}),
}
"""The learning experiments: name -> (what it runs, the grid, the behaviours, keep_best's validation scenarios,
the baseline its effects are measured against). "views" runs its grid through both views (VIEW_EXPERIMENTS)."""
VIEW_EXPERIMENTS = ("views",)
"""The experiments that run their grid twice, through the oracle view and through the View Classifier,
and measure the classifier's against the oracle's seed by seed."""


def learning_spec(name: str, seeds: int = 20, tests: int = 20, budgets: Sequence[int] = CURVE_BUDGETS,
                  view: str = "oracle", map: str = "paper") -> SweepSpec:
    """The sweep of learning experiment ``name`` (a key of LEARNING_EXPERIMENTS)."""
    check_choice("learning_spec", "name", name, tuple(LEARNING_EXPERIMENTS))
    _, grid, behaviours, keep, _ = LEARNING_EXPERIMENTS[name]
    return SweepSpec("grid", grid, behaviours=behaviours, seeds=seeds, budgets=tuple(budgets), tests=tests,
                     keep=keep, view=view, map=map)


def learning_curves(out_dir, experiments: Sequence[str] | None = None, seeds: int = 20, tests: int = 20,
                    budgets: Sequence[int] = CURVE_BUDGETS, view: str = "oracle", workers: int | None = None,
                    report_only: bool = False, progress=None, command: str = "") -> tuple:
    """Run the learning experiments (names of LEARNING_EXPERIMENTS; all by default) into the folder
    out_dir, one rows file each (resumable: finished runs are read back), a view experiment through
    both views; report_only reads back only. Writes the report (learning_report) and returns
    (its path, {name: SweepResult})."""
    names = list(dict.fromkeys(experiments or LEARNING_EXPERIMENTS))
    specs, baselines = {}, {}
    for n in names:
        if n in VIEW_EXPERIMENTS:                # through both views: the classifier's measured against the oracle's
            for through, file in (("oracle", n), ("classifier", f"{n}-classifier")):
                specs[file] = learning_spec(n, seeds=seeds, tests=tests, budgets=budgets, view=through)
                baselines[file] = LEARNING_EXPERIMENTS[n][4]
        else:
            specs[n] = learning_spec(n, seeds=seeds, tests=tests, budgets=budgets, view=view)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise NavmemError(f"-o {out_dir} is a file: give a folder for the rows, the report and the plots")
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda message: None)
    results = {}
    for name, spec in specs.items():
        if report_only:
            found = saved_rows(spec, out / f"{name}.jsonl")
            if found is not None:
                results[name] = found
            continue
        say(f"{name}: {LEARNING_EXPERIMENTS[name.removesuffix('-classifier')][0]}")
        results[name] = sweep(spec, out / f"{name}.jsonl", workers=workers, progress=progress)
    if not results:
        raise NavmemError(f"{out} holds no rows of " + ", ".join(names) + ": run without --report-only first")
    return learning_report(results, out, baselines=baselines, command=command), results


# -- the upper level: learning which behaviour to pick, task after task ----------

UPPER_CONDITIONS = {
    "routes": "a priori routes (the default: the route's behaviour starts at prior 5, +1 a region gained)",
    "scratch": "from scratch: no a priori routes and no reward for regions gained, only +10 at the target",
    "random": "random choices at every crossing (exploration 1, nothing learned that is used)",
}
"""The conditions upper_level_curve compares."""


def upper_level_curve(learners: dict, perceive, condition: str = "scratch", tasks: int = 1000, block: int = 50,
                      map="paper", seed: int = 0, progress=None, max_activations: int = 40,
                      region_frames: int | None = None) -> dict:
    """The upper level learning over ``tasks`` navigation tasks (each learning as it goes), measured in
    blocks of ``block`` tasks: success with its Wilson interval, and activations and region changes per
    task against the shortest route's region changes. ``learners``: the behaviours' tables (used, not
    changed); condition: a key of UPPER_CONDITIONS; a task fails after max_activations; region_frames:
    CoordinatorSettings.region_frames (None: its default, 4).
    Returns {"blocks": [...], "condition", ...}."""
    check_choice("upper_level_curve", "condition", condition, tuple(UPPER_CONDITIONS))
    check_range("upper_level_curve", "tasks", tasks, 1, 10_000_000, integer=True)
    check_range("upper_level_curve", "block", block, 1, tasks, integer=True)
    settings = {"routes": {}, "scratch": {"prior": 0.0, "closer": 0.0},
                "random": {"prior": 0.0, "closer": 0.0, "epsilon": 1.0}}[condition]
    if region_frames is not None:
        settings["region_frames"] = region_frames
    settings = CoordinatorSettings(max_activations=max_activations, **settings)
    c = Coordinator(map, learners, perceive, settings=settings, seed=seed)
    rng, blocks, done = np.random.default_rng([seed, 13]), [], []
    for k in range(1, tasks + 1):
        done.append(c.navigate(learn=True, rng=rng))
        if k % block == 0 or k == tasks:
            part = done[-(k - (len(blocks) * block)):]
            ok = sum(t.success for t in part)
            shortest = [c.map.hops(t.target)[t.start] for t in part]
            blocks.append({"tasks": k, "success": ok / len(part), "interval": wilson_interval(ok, len(part)),
                           "activations": float(np.mean([t.activations for t in part])),
                           "regions": float(np.mean([t.regions for t in part])),
                           "shortest": float(np.mean(shortest))})
            if progress:
                progress(f"{condition}: {k}/{tasks} tasks, success {100 * ok / len(part):.0f}% in the last {len(part)}")
    return {"condition": condition, "what": UPPER_CONDITIONS[condition], "blocks": blocks, "map": c.map.name,
            "perception": perception_text(perceive), "max_activations": max_activations,
            "region_frames": settings.region_frames}


def perception_text(perceive) -> str:
    """Where a perception's class of region and class of view come from, in words (for a report's header)."""
    region = getattr(perceive, "region", "truth")
    view = getattr(perceive, "view", None)
    if view is None:
        return (f"the oracle view ({perceive.n_views} classes of view from the true distances), "
                "the class of region true")
    return ("the class of region " + ("true" if region == "truth" else "from the Region Classifier")
            + f", the class of view from the View Classifier ({perceive.n_views} classes) "
            + ("over the true depth (no stereo matching)" if view == "truth" else "through the cameras"))


def format_upper(curves: list) -> str:
    """upper_level_curve results as Markdown: a row per block of tasks of every condition."""
    lines = ["Success of each block of tasks with its Wilson 95% interval; activations and region changes per task "
             "against the shortest route's region changes (the same tasks' mean).", "",
             "| condition | tasks so far | success | activations per task | region changes per task | shortest route |",
             "|---|---|---|---|---|---|"]
    for curve in curves:
        for b in curve["blocks"]:
            lo, hi = b["interval"]
            lines.append(f"| {curve['condition']} | {b['tasks']} | {100 * b['success']:.0f}% [{100 * lo:.0f}, "
                         f"{100 * hi:.0f}] | {b['activations']:.1f} | {b['regions']:.1f} | {b['shortest']:.1f} |")
    return "\n".join(lines)


def upper_level_report(curves: list, out_dir, command: str = "", robot: str = "the bundled robot's",
                       stem: str = "upper", seconds: float | None = None) -> Path:
    """Write the upper level's curves to out_dir/STEM.md and the plot out_dir/STEM.png; returns STEM.md.
    ``robot`` names whose behaviour tables were used; the header says the map, the perception (its view
    source), a task's most activations and the machine's load."""
    from navmem_lab.plots import plot_upper
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    first = curves[0]
    took = "" if seconds is None else f" It took {seconds / 60:.1f} min under that load."
    lines = [f"# navmem: the upper level, learning (map {first['map']})", "",
             f"Made {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}" + (f" by `{command}`" if command else "")
             + f"; machine load {load[0]:.1f}, {load[1]:.1f}, {load[2]:.1f} on {os.cpu_count()} cores.{took} Map "
             f"{first['map']}; {robot} behaviour tables (learned under DEFAULT_REWARDS), used and not changed; "
             f"perception: {first.get('perception', 'not recorded')}; a task fails after "
             f"{first.get('max_activations', 40)} activations; a region counts as left after "
             f"{first.get('region_frames', 4)} decisions in the next one (CoordinatorSettings.region_frames).", ""]
    lines += [f"- {c['condition']}: {c['what']}" for c in curves]
    lines += ["", format_upper(curves), "", f"![upper]({stem}.png)", ""]
    plot_upper(curves, out / f"{stem}.png", title=f"map {first['map']}")
    path = out / f"{stem}.md"
    atomic_write(path, lambda f: f.write("\n".join(lines).encode()))
    return path


def upper_level_curves(tasks: int, out_dir, map="paper", region_frames: int | None = None, progress=None,
                       command: str = "") -> Path:
    """The upper level's curves with the map's bundled robot: from scratch over ``tasks`` tasks, with
    the a priori routes and at random over a fifth of them, in blocks of a twentieth; written by
    upper_level_report (its path returned). ``map``: a Map or the name/path of one."""
    check_range("curves", "upper", tasks, 5, 10_000_000, integer=True)
    if region_frames is not None:
        check_range("curves", "region_frames", region_frames, 1, 100, integer=True)
    m = map if isinstance(map, Map) else load_map(map)
    robot = bundled_robot(m.name)
    if robot is None:
        raise NavmemError(f"map {m.name!r} has no bundled robot (models/{m.name}-robot.npz): the upper level "
                          f"needs its tables (`navmem demo --map {m.name} --train --iterations 10000 --keep-best 20 "
                          f"--save-robot models/{m.name}-robot.npz` makes one)")
    t0 = time.perf_counter()
    pim, learners = load_robot(robot, m, progress=progress)
    perceive = PIMPerception(pim, region="truth", view="truth")
    block = max(1, tasks // 20)
    few = max(block, tasks // 5)
    curves = [upper_level_curve(learners, perceive, "scratch", tasks, block, map=m, progress=progress,
                                region_frames=region_frames)]
    curves += [upper_level_curve(learners, perceive, c, few, block, map=m, progress=progress,
                                 region_frames=region_frames) for c in ("routes", "random")]
    stem = ("upper" if m.name == "paper" else f"upper-{m.name}") + (
        "" if region_frames is None else f"-frames{region_frames}")
    return upper_level_report(curves, out_dir, command=command, robot=f"the bundled robot {robot.name}",
                              stem=stem, seconds=time.perf_counter() - t0)
