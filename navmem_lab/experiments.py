"""navmem_lab.experiments: the paper's experiments, and measuring the image module.

reproduce() writes the paper's Figures 4-8 and a report: the Processing Image Module trained and
evaluated, every behaviour learned alone (in parallel processes, resumable), then navigation
tasks through the coordinator. ablation() compares the turned-angle memory (arcs 8 against 1) or
Dyna planning (5 steps against 0) over seeds. evaluate_pim() measures the Region Classifier and
the View Classifier on held-out views, beside the 1-NN baseline (nearest_neighbour_regions).

Uses from navmem.py: true_profiles and the PIM's settings (4. Processing Image Module),
LearningSettings (5), train_behaviour, PIMPerception, scenarios, Coordinator and their settings
(8. Coordinator), the behaviour registry (7. Behaviours), load_map (1. Map); from the lab: its
model files (model_files), train_pim, make_view_data, make_entry_views and views_rng (training).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navmem import (
    REWARD_SET_NAMES,
    SUCCESS_OUTCOMES,
    BehaviourSettings,
    CameraSettings,
    Coordinator,
    CoordinatorSettings,
    LearningSettings,
    NavmemError,
    PIMPerception,
    RegionSettings,
    ViewSettings,
    __version__,
    behaviour_registry,
    check_range,
    load_map,
    scenarios,
    train_behaviour,
    true_profiles,
)
from navmem_lab.localisation import navigation_tasks, summarise_tasks, with_region_classifier
from navmem_lab.model_files import atomic_write, load_learner, load_pim, map_text, save_pim, train_with_checkpoint
from navmem_lab.plots import close_figures, plot_paper_figures
from navmem_lab.progress import progress_bar
from navmem_lab.stats import bootstrap_interval, confusion_matrix, wilson_interval
from navmem_lab.sweeps import (
    SweepResult,
    SweepSpec,
    default_workers,
    format_duration,
    learned_after,
    run_calls,
    scaled_estimate,
    sweep,
    sweep_table,
)
from navmem_lab.training import (
    PIMDataSettings,
    TrainedPIM,
    check_trained,
    make_entry_views,
    make_view_data,
    train_pim,
    views_rng,
)


def nearest_neighbour_regions(train_images, train_region, images) -> np.ndarray:
    """The flat baseline: the class (of region) of the nearest training view over all 600 reduced pixels, (N,)."""
    A = np.asarray(train_images, np.float32).reshape(len(train_images), -1)
    B = np.asarray(images, np.float32).reshape(len(images), -1)
    a2 = (A * A).sum(axis=1)
    nearest = np.concatenate([np.argmin(a2 - 2 * B[i:i + 512] @ A.T, axis=1)      # + |b|²: same argmin
                              for i in range(0, len(B), 512)])
    return np.asarray(train_region)[nearest]


def evaluate_pim(pim: TrainedPIM, seed: int | None = None, per_region: int | None = None,
                 progress=None) -> dict:
    """Held-out accuracy of the Region Classifier and of the 1-NN baseline, in one run, and of the
    View Classifier.

    The class of region is measured where the coordinator asks for it: on held-out views taken on
    entering a region, facing in (make_entry_views; ``per_region`` a place, default
    pim.data.test_per_region), drawn afresh with ``seed`` (by default the training seed + 1; the
    training seed itself is refused), with the training's sensor noise. Returns 'classes' (the
    map's classes of region), 'class_of_region' and 'baseline' (fractions right), 'by_class'
    (fraction right per class), 'n' and the 'confusion' matrix (true x read class); then, on
    views anywhere (make_view_data, ``per_region`` a region), 'class_of_view' (the share whose class
    of view from the stereo pair is the one from the renderer's true depth), 'n_views' and the
    median relative error of the stereo profiles, 'profile_error'.
    """
    pim = check_trained(pim, "evaluate_pim")
    seed = pim.seed + 1 if seed is None else seed
    check_range("evaluate_pim", "seed", seed, 0, None, integer=True)
    if seed == pim.seed:
        raise NavmemError(f"the held-out views need a seed other than the training seed {pim.seed}")
    per_region = pim.data.test_per_region if per_region is None else per_region
    check_range("evaluate_pim", "per_region", per_region, 1, 100_000, integer=True)
    with progress_bar(progress, 0, "held-out entry views", "view") as bar:
        entry = make_entry_views(pim.cameras, per_region, views_rng(seed, "test_entry"), pim.data,
                                 pim.view.settings.rows, bar.count)
    read = pim.region.predict(entry.images)
    near = nearest_neighbour_regions(*pim.baseline, entry.images)
    n = len(pim.classes)
    confusion = confusion_matrix(entry.place_class, read, n)
    out = {"seed": seed, "map": pim.map.name, "classes": pim.classes, "n": len(entry),
           "class_of_region": float(np.mean(read == entry.place_class)),
           "baseline": float(np.mean(near == entry.place_class)), "confusion": confusion,
           "by_class": {pim.classes[c]: float(confusion[c, c] / max(1, confusion[c].sum())) for c in range(n)}}
    with progress_bar(progress, 0, "held-out views", "view") as bar:
        views = make_view_data(pim.cameras, per_region, views_rng(seed, "test"), pim.data, pim.view.settings.rows,
                               bar.count)
    truth = true_profiles(views.depth, pim.view.settings)
    stereo = pim.profiles(views.strips)
    out["n_views"] = len(views)
    out["class_of_view"] = float(np.mean(pim.view.predict(stereo) == pim.view.predict(truth)))
    out["profile_error"] = float(np.median(np.abs(stereo - truth) / truth))
    return out


def _peak_memory_mb() -> tuple:
    """The peak resident memory [MB] of this process and of its largest finished child (0 if none)."""
    try:
        import resource
    except ImportError:                                   # Windows: not measured
        return 0.0, 0.0
    unit = 1 if sys.platform == "darwin" else 1024        # ru_maxrss: bytes on macOS, KiB on Linux
    return tuple(resource.getrusage(who).ru_maxrss * unit / 2 ** 20
                 for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def _reproduce_behaviour(out: Path, name: str, iterations: int, tests: int, keep: int, seed: int, cameras: bool):
    """One behaviour of `reproduce`: learn it (resuming its checkpoint) and test it through the
    cameras. A task of its own, so that the behaviours can learn in parallel processes."""
    pim = load_pim(out / "pim.npz")
    learn_with = PIMPerception(pim, region="truth", view="cameras" if cameras else "truth")
    b = behaviour_registry()[name]
    learner = train_with_checkpoint("paper", b, iterations, out / "tables" / f"{b.name}.npz", learn_with, seed=seed,
                                    keep_best=keep)
    learner.perceive = PIMPerception(pim, region="truth", view="cameras")
    test = learner.test(tests, seed=seed + 1)
    ok = sum(a.outcome in SUCCESS_OUTCOMES for a in test)
    final_ok = ok
    if learner.live_q is not None:            # the final, unselected table, on the same fresh scenarios
        kept_q, learner.q = learner.q, learner.live_q
        final_ok = sum(a.outcome in SUCCESS_OUTCOMES for a in learner.test(tests, seed=seed + 1))
        learner.q = kept_q
    kept = learner.kept or {"iterations": learner.iterations, "score": float("nan")}
    row = (b.name, "at sight" if b.at_sight else "blind", len(learner.history),
           f"{kept['iterations']} ({100 * kept['score']:.0f}%)", ok / len(test),
           float(np.mean([a.contacts for a in test])), final_ok / len(test), learned_after(learner.history))
    return row, learner.history, test, learner.q


def _reproduce_navigation(coordinator: Coordinator, name: str, known: bool, tasks: int, seed: int) -> tuple:
    """One navigation condition of `reproduce` (map ``name``): ``tasks`` tests, (summarise_tasks of them,
    contacts per region crossed, the (true, read) classes of region the belief was updated with)."""
    rows = navigation_tasks(coordinator, known, tasks, seed)
    done = coordinator.tasks[-tasks:]
    crossed = max(1, sum(t.regions for t in done))
    return summarise_tasks(rows), sum(t.contacts for t in done) / crossed, list(coordinator.reads)


def _rate(rate: float, n: int) -> str:
    """A success rate of n tests with its Wilson 95% interval, in percent."""
    low, high = wilson_interval(round(rate * n), n)
    return f"{100 * rate:.0f}% [{100 * low:.0f}, {100 * high:.0f}]"


_MEMORY_BEHAVIOURS = ("curve_turn_right", "curve_turn_left")


def _memory_ablation(quick: bool, workers: int, rows: Path, progress) -> SweepResult:
    """The memory ablation of `reproduce`: turn right and turn left, 8 arcs against 1, through `sweep`,
    each run's row kept in ``rows`` as it ends (a resumed run does only the runs missing there)."""
    spec = SweepSpec("memory", behaviours=_MEMORY_BEHAVIOURS, seeds=2 if quick else 10,
                     iterations=400 if quick else 10_000, tests=5 if quick else 40)
    return sweep(spec, rows, workers=0 if workers <= 1 else workers, progress=progress)


def _reproduce_pim(path: Path, map_name: str, seed: int, data: PIMDataSettings, progress) -> TrainedPIM:
    """The image module of map ``map_name`` for `reproduce`: the one saved at ``path`` by an earlier
    run into the folder if it was trained with these settings (it says so), else trained and saved."""
    say = progress or (lambda message: None)
    if path.is_file():
        try:
            saved = load_pim(path)
        except NavmemError as err:
            say(f"image module of map {map_name}: training it again, as {err}")
        else:
            same = (saved.seed == seed and saved.data == data and map_text(saved.map) == map_text(load_map(map_name))
                    and saved.cameras.settings == CameraSettings() and saved.view.settings == ViewSettings()
                    and saved.region.settings == RegionSettings())
            if same:
                say(f"image module of map {map_name}: reusing {path}, trained with this run's settings")
                return saved
            say(f"image module of map {map_name}: training it again, as {path} was trained with other settings")
    with progress_bar(progress, 0, f"image module of map {map_name}: training views", "view") as bar:
        pim = train_pim(map_name, seed=seed, data=data, progress=say, count=bar.count)
    save_pim(path, pim)
    return pim


def _memory_lines(result: SweepResult) -> list:
    """Section 4 of the report: with and without the turned angle, and the gain, each with its interval."""
    spec = result.spec
    table = {(r["behaviour"], r["setting"]["arcs"]): r for r in sweep_table(result, "success")}
    lines = [f"## Memory ablation: the blind curves with and without the turned angle ({spec.seeds} seeds, "
             f"{spec.iterations} decisions, {spec.tests} tests each; {spec.reward_set}, oracle view)", "",
             "Mean test success over seeds with a 95% bootstrap interval over seeds; the gain is paired by seed.", "",
             "| behaviour | with the turned angle (8 arcs) | without (1 arc) | gain [points] |", "|---|---|---|---|"]
    for name in spec.behaviours:
        on, off = table[(name, 8)], table[(name, 1)]
        gains = [100 * (a - b) for a, b in zip(on["values"], off["values"])]
        low, high = bootstrap_interval(gains)
        cell = lambda r: f"{100 * r['mean']:.1f}% [{100 * r['low']:.1f}, {100 * r['high']:.1f}]"
        lines.append(f"| {name} | {cell(on)} | {cell(off)} | {np.mean(gains):+.1f} [{low:+.1f}, {high:+.1f}] |")
    return lines


QUICK_NOTE = ("Quick budgets only check that the pipeline runs end to end: 400 decisions a behaviour and 2 "
              "navigation tasks learn next to nothing, so low scores (0% navigation) are expected; the "
              "paper's figures come from a full run (without --quick).")
"""What a quick run of reproduce says about its figures, in its report and on the command line."""


REPRODUCE_SECONDS = {"full": (50.0, 303.0), "quick": (5.3, 13.0)}
"""What `reproduce` took on the project's 2-core machine, idle, on its 2 default workers, at
PROBE_SECONDS_PER_DECISION: (seconds of its phases in one process: the image modules, their evaluation,
the upper level learning; worker-seconds of the rest: the behaviours, the navigation tests, the memory
ablation), for the full and the quick budgets."""


def reproduce_time(quick: bool = False, workers: int | None = None, per_decision: float | None = None) -> tuple:
    """(seconds, a line saying so) that `reproduce` will take here: REPRODUCE_SECONDS, the worker-seconds
    over ``workers`` (one a core at most), scaled by a decision's time measured now (``per_decision``,
    default probe_rate()) against PROBE_SECONDS_PER_DECISION."""
    if workers is not None:
        check_range("reproduce", "workers", workers, 1, 256, integer=True)
    alone, work = REPRODUCE_SECONDS["quick" if quick else "full"]
    n = default_workers() if workers is None else min(workers, default_workers())       # one a core at most
    what = f"{'quick' if quick else 'full'} budgets on {n} worker{'s' if n > 1 else ''}"
    return scaled_estimate(alone + work / n, what, per_decision,
                           f"; it took {format_duration(alone + work / 2)} on the project's 2-core machine")


def check_reproduce_output(out_dir, quick: bool = False, seed: int = 0, cameras: bool = False) -> tuple:
    """What `reproduce` checks before any work, writing nothing: the folder (not a file), and the run
    stamp of an earlier run into it (readable, with this run's settings: the tables in out/tables are
    checkpoints, and an interrupted run resumes from them). Returns (folder, stamp, its PIMDataSettings,
    (iterations, tests, tasks, keep))."""
    out = Path(out_dir)
    check_range("reproduce", "seed", seed, 0, None, integer=True)
    if out.exists() and not out.is_dir():
        raise NavmemError(f"{out} is a file: reproduce writes into a folder; give a new folder's name")
    budgets = (400, 3, 2, 2) if quick else (10_000, 40, 50, 20)
    data = PIMDataSettings(per_region=10, val_per_region=5, test_per_region=5) if quick else PIMDataSettings()
    run = {"seed": seed, "quick": quick, "cameras": cameras, "navmem": __version__,
           "camera_settings": dataclasses.asdict(CameraSettings()), "view_settings": dataclasses.asdict(ViewSettings()),
           "pim_data": dataclasses.asdict(data)}
    stamp = out / "run.json"
    if stamp.exists():
        try:
            before = json.loads(stamp.read_text(encoding="utf-8"))
        except (ValueError, OSError):
            raise NavmemError(f"{stamp} is not a navmem run stamp (damaged?); write into a new folder") from None
        run = json.loads(json.dumps(run))                       # as it reads back (tuples become lists)
        if before != run:
            other = sorted(k for k in set(before) | set(run) if before.get(k) != run.get(k))
            raise NavmemError(f"{out} holds a run with other settings (it differs in {', '.join(other)}: "
                              f"{json.dumps({k: before.get(k) for k in other})}); write into a new folder")
    return out, run, data, budgets


def reproduce(out_dir, quick: bool = False, seed: int = 0, cameras: bool = False, progress=None,
              workers: int | None = None) -> dict:
    """The paper's experiments in one run: train the image module, learn the fifteen behaviours,
    test them, draw Figures 4-8, learn and test the upper level on navigation tasks, write a report.

    The behaviours learn with the true region and the true distance profile's class of view (the
    PIMPerception ground-truth switch, so that learning fits the time budget); testing and
    navigation see through the cameras (cameras=True makes learning see through them too).
    quick=True shrinks every budget, for the tests. The behaviours, and then the three navigation
    tests, run in ``workers`` processes (default: one per core; 1 runs all here): every one has
    its own seeded random stream, so the results are the same, bit for bit, whatever the number.
    The workers are started fresh ("spawn") and import the calling script again: in a script,
    call reproduce under ``if __name__ == "__main__":``.
    With ``progress``, it first says how long it will take (reproduce_time), once its checks pass.
    Returns the figures of the report, its seconds and its peak memory (peak_mb: this process and its
    largest worker [MB]).
    """
    workers = default_workers() if workers is None else workers
    check_range("reproduce", "workers", workers, 1, 256, integer=True)
    out, run, data, (iterations, tests, tasks, keep) = check_reproduce_output(out_dir, quick, seed, cameras)
    if progress and not getattr(progress, "quiet", False):      # every check passed: the time the rest takes
        progress(reproduce_time(quick, workers)[1])
    out.mkdir(parents=True, exist_ok=True)
    stamp = out / "run.json"
    atomic_write(stamp, lambda f: f.write(json.dumps(run).encode()))
    say = progress or (lambda message: None)
    t0 = time.perf_counter()
    done = sorted(p.stem for p in (out / "tables").glob("*.npz")) if (out / "tables").is_dir() else []
    kept = [f"its image module{'s' if (out / 'pim-paper-painted.npz').is_file() else ''}"] \
        if (out / "pim.npz").is_file() else []
    kept += [f"{len(done)} behaviours have a checkpoint there, and go on from it"] if done else []
    if kept:
        say(f"resuming the run in {out}: " + "; ".join(kept))
    pim = _reproduce_pim(out / "pim.npz", "paper", seed, data, progress)
    registry = behaviour_registry()
    (out / "tables").mkdir(exist_ok=True)
    names = [b.name for b in registry if scenarios(load_map("paper"), b)]          # turn_back has no dead end here
    with progress_bar(progress, len(names), "behaviours", "behaviour") as bar:
        report = lambda k, r: bar.step(f"{r[0][0]}: {r[0][2]} activations learning, table kept after {r[0][3]}, "
                                       f"{round(r[0][4] * tests)}/{tests} right in testing")
        results = run_calls([(_reproduce_behaviour, (out, n, iterations, tests, keep, seed, cameras))
                              for n in names], workers, report)
    rows = [r[0] for r in results]
    # The alike map's image module and both evaluations after the behaviours: each has its own seeded
    # views, so the order changes no figure, and a run stopped while learning gets there sooner.
    painted = with_region_classifier(pim, _reproduce_pim(out / "pim-paper-painted.npz", "paper-painted", seed, data,
                                                         progress))
    ev = {"paper": evaluate_pim(pim, progress=say), "paper-painted": evaluate_pim(painted, progress=say)}
    for name, e in ev.items():
        say(f"image module, map {name}: class of region {100 * e['class_of_region']:.1f}% on held-out entry views "
            f"(1-NN {100 * e['baseline']:.1f}%)")
    see = PIMPerception(pim, region="truth", view="cameras")        # behaviours tested through the cameras
    navigate_with = {"paper": PIMPerception(pim, region="pim", view="cameras"),
                     "paper-painted": PIMPerception(painted, region="pim", view="cameras")}
    learners = {}
    for n, (_, _, test, _) in zip(names, results):
        learners[n] = load_learner(out / "tables" / f"{n}.npz", see, registry)     # acts by its kept table
        if n == "cross_corridor":
            cross_test = test
    cross, right = learners["cross_corridor"], learners["curve_turn_right"]
    figures = plot_paper_figures(out, cross.history, cross_test, right.history)
    close_figures()
    coordinator = Coordinator("paper", learners, navigate_with["paper"], seed=seed,
                              settings=CoordinatorSettings(max_activations=4) if quick else None)
    with progress_bar(progress, tasks, "navigation: the upper level learning", "task") as bar:
        for _ in range(tasks):
            task = coordinator.navigate(learn=True)
            bar.step(f"{'reached' if task.success else 'missed'} the target")
    conditions = (("paper", True), ("paper", False), ("paper-painted", True), ("paper-painted", False))
    calls = []
    for name, known in conditions:
        c = Coordinator(name, learners, navigate_with[name], settings=coordinator.settings, seed=seed)
        c.q = coordinator.q.copy()                          # what the upper level learned (the same layout)
        calls.append((_reproduce_navigation, (c, name, known, tasks, seed)))
    with progress_bar(progress, len(calls), f"navigation: {len(calls)} tests of {tasks} tasks", "test") as bar:
        start = lambda k: "known" if conditions[k][1] else "unknown"
        tell = lambda k, r: bar.step(f"map {conditions[k][0]}, {start(k)} start: "
                                     f"{100 * r[0]['success']:.0f}% reached the target")
        results = dict(zip(conditions, run_calls(calls, workers, tell)))
    used = {name: [z for (n, _), r in results.items() if n == name for z in r[2]] for name in navigate_with}
    memory = _memory_ablation(quick, workers, out / "memory.jsonl", progress)
    seconds = time.perf_counter() - t0
    peak = _peak_memory_mb()
    lines = ["# navmem reproduce", "", f"seed {seed}, {'quick' if quick else 'full'} budgets, {seconds:.0f} s "
             f"({workers} worker process{'es' if workers > 1 else ''}), peak memory {peak[0]:.0f} MB"
             + (f" (the largest worker {peak[1]:.0f} MB)" if peak[1] else ""), "",
             f"Reward set {REWARD_SET_NAMES[BehaviourSettings().rewards]}. View source: the behaviours learn "
             f"through {'the View Classifier (cameras)' if cameras else 'the oracle view (true-depth class of view)'}"
             " and are tested through the View Classifier.", "",
             "## Image module, per map (held-out views, sensor noise on)", "",
             "The class of region is what the views tell on entering a region, facing in (its openings; "
             "and its palette where regions are painted): measured on held-out entry views, beside the 1-NN "
             "baseline on the same views, and as the coordinator used it in the navigation tests below "
             "(the class most read at the decisions past each border, against the true one). The class of "
             "view: the share of held-out views whose class from the stereo pair is the one from the "
             "renderer's true depth.", "",
             "| map | class of region | 1-NN baseline | as the coordinator used it | class of view | "
             "stereo profile error |", "|---|---|---|---|---|---|"]
    for name, e in ev.items():
        reads = used[name]
        share = f"{100 * np.mean([a == b for a, b in reads]):.1f}% of {len(reads)}" if reads else "-"
        lines.append(f"| {name} | {100 * e['class_of_region']:.1f}% of {e['n']} | {100 * e['baseline']:.1f}% | "
                     f"{share} | {100 * e['class_of_view']:.1f}% | {100 * e['profile_error']:.1f}% |")
    lines += ["",
             f"## Behaviours: {iterations} decisions of learning each (true region and true-depth "
             f"class of view{', cameras' if cameras else ''}), {tests} test activations through the cameras "
             "(class of view from the PIM, true region)", "",
             f"Each acts by the table, of those after every thousand decisions, whose frozen policy did best "
             f"on {keep} validation scenarios (keep_best). Beside it, the final unselected table on the same "
             f"fresh test scenarios: their gap is the selection's optimism. Wilson 95% intervals over the "
             f"{tests} tests; learned_after (activations until 5 successes in a row while exploring) is secondary.",
             "", "| behaviour | inputs | activations learning | learned_after | table kept after (validation) "
             "| final table | kept table | contacts per test |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {n} | {w} | {a} | {'never' if la is None else la} | {k} | {_rate(f, tests)} | {_rate(r, tests)} "
              f"| {c:.1f} |" for n, w, a, k, r, c, f, la in rows]
    lines += ["", *_memory_lines(memory)]
    lines += ["", f"## Navigation tasks, per map ({tasks} learning on the alike map, then {tasks} tests each)", "",
              "The class of region from the Region Classifier, the class of view from the cameras; the coordinator "
              "acts on its belief over places (a known start is certain, an unknown one uniform). Localisation: "
              "region crossings until the belief was certain and right, beside the fewest the map itself needs "
              "from that start (`navmem aliasing --upper`).", "",
              "| map | start | success [Wilson 95%] | activations per task | region changes per task | shortest route "
              "| within 1.5 x shortest + minimum | crossings until certain (median) | the map's minimum (median) "
              "| contacts per region crossed |", "|---|---|---|---|---|---|---|---|---|---|"]
    for (name, k), (f, contacts, _) in results.items():
        low, high = f["success_interval"]
        median = "-" if f["localised_median"] is None else f"{f['localised_median']:g}"
        minimum = "-" if f["minimum_median"] is None else f"{f['minimum_median']:g}"   # every start needs a landmark
        lines.append(f"| {name} | {'known' if k else 'unknown'} | {100 * f['success']:.0f}% [{100 * low:.0f}, "
                     f"{100 * high:.0f}] | {f['activations']:.1f} | {f['regions']:.1f} | {f['shortest']:.1f} | "
                     f"{100 * f['within_budget']:.0f}% | {median} | {minimum} | "
                     f"{contacts:.1f} |")
    lines += ["", "Figures: " + ", ".join(figures), ""]
    lines[3:3] = [QUICK_NOTE, ""] if quick else []         # right under the header
    report = out / "report.md"
    atomic_write(report, lambda f: f.write("\n".join(lines).encode()))
    return {"report": report, "seconds": seconds, "peak_mb": peak, "pim": ev, "behaviours": rows, "navigation": results,
            "memory": sweep_table(memory, "success"), "figures": [out / n for n in figures]}


def ablation(kind: str, seeds: int = 5, iterations: int = 10_000, behaviours: Sequence[str] | None = None,
             tests: int = 40, perceive=None, progress=None) -> list:
    """The paper's claims, measured: rows (behaviour, variant, mean, spread, per-seed values).

    kind 'memory': test success of the blind behaviours with the turned angle (8 arcs) and
    without it (1 arc). kind 'dyna': activations of learning until 5 successes in a row, with
    Dyna planning (5 updates a step) and without it (plain Q-learning); a run that never gets
    there counts as all its activations.
    """
    registry = behaviour_registry()
    check_range("ablation", "seeds", seeds, 1, 1000, integer=True)
    check_range("ablation", "iterations", iterations, 1, None, integer=True)
    check_range("ablation", "tests", tests, 1, 100_000, integer=True)
    for name in behaviours or ():              # every name before any learning: a typo costs nothing
        b = registry[name]
        if kind == "memory" and "class_of_turned_angle" not in b.inputs:
            raise NavmemError(f"behaviour {name} does not use the turned angle: the memory ablation cannot "
                              "change it; choose among " + ", ".join(
                                  x.name for x in registry if "class_of_turned_angle" in x.inputs))
    if kind == "memory":
        names = behaviours or [b.name for b in registry if "class_of_turned_angle" in b.inputs and b.exit != "away"
                               and scenarios(load_map("paper"), b)]
        variants = {"memory (8 arcs)": (BehaviourSettings(arcs=8), LearningSettings()),
                    "no memory (1 arc)": (BehaviourSettings(arcs=1), LearningSettings())}
    elif kind == "dyna":
        names = behaviours or ["cross_corridor", "curve_turn_right"]
        variants = {"Dyna (5 planning steps)": (BehaviourSettings(), LearningSettings(planning_steps=5)),
                    "plain Q-learning": (BehaviourSettings(), LearningSettings(planning_steps=0))}
    else:
        raise NavmemError(f"unknown ablation {kind!r}; the ablations are memory, dyna")
    bar = progress_bar(progress, len(names) * len(variants) * seeds, f"{kind} ablation", "run")
    rows = []
    for name in names:
        b = registry[name]
        for variant, (settings, learning) in variants.items():
            values = []
            for seed in range(seeds):
                learner = train_behaviour("paper", b, iterations, perceive, seed=seed, learning=learning,
                                          settings=settings)
                if kind == "memory":
                    test = learner.test(tests, seed=seed + 1000)
                    values.append(sum(a.outcome == "right_region" for a in test) / len(test))
                else:
                    values.append(learned_after(learner.history) or len(learner.history))
                bar.step(f"{name}, {variant}, seed {seed}: {values[-1]:.3g}")
            rows.append((name, variant, float(np.mean(values)), float(np.std(values)), values))
    bar.close()
    return rows


def format_pim_evaluation(r: dict, pim: TrainedPIM) -> str:
    """evaluate_pim()'s figures as `navmem pim eval` prints them: the class of region against the 1-NN
    baseline and by class, the class of view and the stereo profile's error."""
    pct = lambda key: f"{100 * r[key]:.1f}%"
    lines = [f"class of region (on entering a region, facing in; {r['n']} held-out views): {pct('class_of_region')}",
             f"1-NN baseline class of region: {pct('baseline')}"]
    lines += [f"  {name}: {100 * share:.1f}%" for name, share in r["by_class"].items()]
    lines += [f"class of view from the stereo pair as from the true depth: {pct('class_of_view')}",
              f"stereo profile median relative error: {pct('profile_error')}",
              f"(held-out views of seed {r['seed']}, layer 2 reads {pim.region.settings.layer2_input}, "
              f"trained with seed {pim.seed})"]
    return "\n".join(lines)
