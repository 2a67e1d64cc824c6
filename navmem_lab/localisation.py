"""navmem_lab.localisation: where am I? Navigation and self-localisation figures over seeds.

navigation_tasks() runs navigation tasks through a coordinator and records, for each, whether it
reached its target, its activations against the shortest route, and after how many region crossings
its belief was certain and right, beside the fewest the map itself needs from that start (map_minimum:
the best policy that does not know the truth, its worst case, without a compass). localisation_tasks()
does the same with targets far away, so that there is time to localise. summarise_tasks() turns them
into the report's figures (Wilson intervals), and localisation_figures() runs it all over seeds on the
alike paper map and the painted one: the figures of `navmem localisation` and of reproduce's sections
2 and 5. upper_level_figures() measures the upper level's memory (`navmem upper`). trajectory_frames() records the
frames the coordinator reads the class of region from, on the robot's own trajectories (its looks
squared up after each crossing, or the frames past the borders: CoordinatorSettings.region_look);
trajectory_region_classifier() trains the Region Classifier on them and measures it, and the class
as the coordinator takes it (frame_votes), on held-out trajectories beside the 1-NN baseline.

Uses from navmem.py: load_map, class_of_region (1. Map), RegionClassifier, ProcessingImageModule,
PIMPerception (4, 8), frame_vote (8),
the belief and Coordinator (6. Memory, 8. Coordinator); from the lab: map_minimum and
arrival_yardstick (diagnostics), evaluate_pim (experiments), wilson_interval (stats), train_pim, make_views_at and
TrainedPIM (training).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from navmem import (
    OPPOSITE_SIDE,
    RELATIVE_EXITS,
    TILES,
    Coordinator,
    CoordinatorSettings,
    Map,
    NavmemError,
    PIMPerception,
    PlaceBelief,
    ProcessingImageModule,
    RegionClassifier,
    RegionSettings,
    check_range,
    class_of_region,
    classes_of_region,
    exit_side,
    frame_vote,
    load_map,
    observation_model,
    parse_map,
    places,
)
from navmem_lab.diagnostics import arrival_yardstick, map_minimum
from navmem_lab.progress import progress_bar
from navmem_lab.stats import confusion_matrix, mean_interval, wilson_interval
from navmem_lab.sweeps import scaled_estimate
from navmem_lab.training import PIMDataSettings, TrainedPIM, check_trained, make_views_at, train_pim


def _task_row(task, entry: str, least) -> dict:
    """The row of a navigation Task from a start entered by ``entry``, the map needing ``least`` crossings
    there (None: never) to localise: what it did, and whether it was certain within least + 2."""
    return {"start": task.start, "entry": entry, "target": task.target, "known": task.known, "success": task.success,
            "stopped": task.stopped, "false_arrival": task.stopped and not task.success, "timeout": not task.stopped,
            "restarts": task.restarts, "activations": task.activations, "crossings": task.regions,
            "localised": task.localised, "minimum": least,
            "within": task.localised is not None and least is not None and task.localised <= least + 2}


def _one_task(coordinator: Coordinator, known: bool, rng, minimum: dict, far: bool) -> dict:
    m = coordinator.map
    start = m.regions[rng.integers(len(m.regions))]
    entry = start.openings[rng.integers(len(start.openings))]
    hops = m.hops(start.label)
    if far:                                               # the farthest regions: time to localise
        most = max(hops.values())
        targets = [r for r in m.regions if hops.get(r.label) == most]
    else:
        targets = [r for r in m.regions if r is not start and r.label in hops]
    target = targets[rng.integers(len(targets))]
    task = coordinator.navigate(start.label, target.label, known=known, rng=rng, entry=entry)
    return {**_task_row(task, entry, 0 if known else minimum[(start.label, entry)]),
            "shortest": hops[target.label], "drivable": coordinator.route_length(start.label, entry, target.label)}


def navigation_tasks(coordinator: Coordinator, known: bool, tasks: int, seed: int = 0, done=None) -> list:
    """``tasks`` navigation tasks from random starts (region and side) to random other regions, each
    a dict: start, entry, target, known, success, activations, shortest (region crossings of the
    shortest route), drivable (of the shortest route the behaviours can drive from that start and
    side, Coordinator.route_length: none leaves by its entry but a turn-back), localised (crossings
    until the belief was certain and right, None if never), minimum (the fewest the map needs from
    that start: 0 when known), within (localised <= minimum + 2), and stopped, false_arrival, timeout,
    restarts and crossings (as run_tasks gives them). ``done()``, if given, is called as each task ends."""
    check_range("navigation_tasks", "tasks", tasks, 1, 100_000, integer=True)
    rng = np.random.default_rng([seed, 12, known])
    minimum = map_minimum(coordinator.map)
    return [_done(_one_task(coordinator, known, rng, minimum, far=False), done) for _ in range(tasks)]


def localisation_tasks(coordinator: Coordinator, tasks: int, seed: int = 0, done=None) -> list:
    """Like navigation_tasks from unknown starts, with targets among the regions farthest from the start:
    a task then lasts long enough to show when the robot became sure of its place."""
    check_range("localisation_tasks", "tasks", tasks, 1, 100_000, integer=True)
    rng = np.random.default_rng([seed, 13])
    minimum = map_minimum(coordinator.map)
    return [_done(_one_task(coordinator, False, rng, minimum, far=True), done) for _ in range(tasks)]


def _done(row, done):
    """``row``, once ``done()`` (a progress bar's step, or None) has been told."""
    if done is not None:
        done()
    return row


def summarise_tasks(rows: list) -> dict:
    """The figures of a list of task rows: success and its Wilson interval; activations and region
    changes per task, the shortest route's crossings and the share of tasks within 1.5 x shortest +
    minimum activations; the same against the shortest drivable route ('drivable',
    'within_drivable_budget': None when no row has one); localisation: share certain and right
    within minimum + 2 crossings (with its interval), and the median crossings until certain beside
    the map's own median minimum (either None when no task has one: never certain, or every start
    needs a landmark)."""
    if not rows:
        raise NavmemError("no tasks to summarise")
    n = len(rows)
    ok = sum(r["success"] for r in rows)
    within = sum(r["within"] for r in rows)
    localised = [r["localised"] for r in rows if r["localised"] is not None]
    minimum = [r["minimum"] for r in rows if r["minimum"] is not None]
    budget = sum(r["activations"] <= 1.5 * r["shortest"] + (r["minimum"] or 0) for r in rows)
    drives = [r for r in rows if r.get("drivable") is not None]
    drive_budget = sum(r["activations"] <= 1.5 * r["drivable"] + (r["minimum"] or 0) for r in drives)
    wrong = sum(r.get("false_arrival", False) for r in rows)
    return {"tasks": n, "success": ok / n, "success_interval": wilson_interval(ok, n),
            "false_arrivals": wrong / n, "false_arrivals_interval": wilson_interval(wrong, n),
            "activations": float(np.mean([r["activations"] for r in rows])),
            "shortest": float(np.mean([r["shortest"] for r in rows])),
            "regions": float(np.mean([r["crossings"] for r in rows])),
            "within_budget": budget / n,
            "drivable": float(np.mean([r["drivable"] for r in drives])) if drives else None,
            "within_drivable_budget": drive_budget / len(drives) if drives else None,
            "localised_within": within / n, "localised_interval": wilson_interval(within, n),
            "localised_median": float(np.median(localised)) if localised else None,
            "never_localised": n - len(localised),
            "minimum_median": float(np.median(minimum)) if minimum else None}


def with_region_classifier(pim: ProcessingImageModule, other: TrainedPIM) -> TrainedPIM:
    """``pim`` with the Region Classifier (and its map, its 1-NN baseline) of ``other``: the View
    Classifier stays the one a robot's behaviours learned their classes of view with."""
    other = check_trained(other, "with_region_classifier")
    return TrainedPIM(other.map, other.region, pim.view, other.baseline, other.data, other.seed,
                      pim.cameras.settings, other.timings)


_SPLITS = ("train", "val", "test")


class _Recording:
    """A perception that passes everything on to ``perceive`` and calls ``record(world, entry)`` at
    every class of region asked of it: the coordinator's looks."""

    def __init__(self, perceive, record):
        self._perceive, self._record = perceive, record

    def __getattr__(self, name):
        return getattr(self._perceive, name)

    def __call__(self, world):
        return self._perceive(world)

    def class_of_region(self, world, entry):
        self._record(world, entry)
        return self._perceive.class_of_region(world, entry)


def trajectory_frames(coordinator: Coordinator, tasks: int, seed: int = 0, split: str = "train", done=None) -> dict:
    """The frames the coordinator reads the class of region from, taken on the robot's own
    trajectories over ``tasks`` navigation tasks (half from known starts, half from unknown ones;
    random stream (seed, split)). With CoordinatorSettings.region_look "facing_in" (the default),
    every look it takes: squared up after each crossing, and at an unknown start; with
    "past_border", every decision past a border of a crossing activation (not a go-away: the belief
    is not updated from those). Arrays by frame: 'poses' (N, 3), 'region' (N,) the region entered,
    'place_class' (N,) its class of region entered by the side crossed (index into
    classes_of_region), 'crossing' (N,) which look (border crossing) the frame belongs to."""
    check_range("trajectory_frames", "tasks", tasks, 1, 100_000, integer=True)
    if split not in _SPLITS:
        raise NavmemError(f"trajectory_frames: split {split!r} is not one of " + ", ".join(_SPLITS))
    m = coordinator.map
    names = classes_of_region(m)
    away = {b.name for b in coordinator.behaviours if b.exit == "away"}
    rng = np.random.default_rng([seed, 21, _SPLITS.index(split)])
    out = {"poses": [], "region": [], "place_class": [], "crossing": []}
    crossing = [0]

    def looked(world, entry):
        if world.region is not None and entry in world.region.openings:
            out["poses"].append(tuple(world.pose))
            out["region"].append(world.region.index)
            out["place_class"].append(names.index(class_of_region(m, world.region, entry)))
            out["crossing"].append(crossing[0])
            crossing[0] += 1

    def watch(world, moment):
        if not moment.ended:
            return
        if world.region is not None and world.region.label != moment.region and moment.behaviour not in away:
            side = m.side_towards(world.region, m.region(moment.region))
            if side is not None:
                out["poses"].append(tuple(world.pose))
                out["region"].append(world.region.index)
                out["place_class"].append(names.index(class_of_region(m, world.region, side)))
                out["crossing"].append(crossing[0])
        if moment.outcome is not None:
            crossing[0] += 1

    facing = coordinator.settings.region_look == "facing_in"
    perceive = coordinator.perceive
    if facing:
        coordinator.perceive = _Recording(perceive, looked)
    try:
        for k in range(tasks):
            _done(coordinator.navigate(known=k % 2 == 0, rng=rng, watch=None if facing else watch), done)
    finally:
        coordinator.perceive = perceive
    return {"poses": np.array(out["poses"], float).reshape(-1, 3), "region": np.array(out["region"], np.int64),
            "place_class": np.array(out["place_class"], np.int64), "crossing": np.array(out["crossing"], np.int64)}


def frame_votes(frames: dict, read, k: int) -> tuple:
    """(true class, class voted) of every border crossing of ``frames`` (trajectory_frames), the vote
    taken as the coordinator takes it (navmem.frame_vote) over the last ``k`` frames in the region
    finally entered, ``read`` (N,) being the class read in each frame."""
    read = np.asarray(read)
    true, voted = [], []
    for c in np.unique(frames["crossing"]):
        at = np.flatnonzero(frames["crossing"] == c)
        at = at[frames["region"][at] == frames["region"][at[-1]]][-k:]
        true.append(int(frames["place_class"][at[-1]]))
        voted.append(int(frame_vote(read[at].tolist())))
    return np.array(true, np.int64), np.array(voted, np.int64)


TRAJECTORY_REGION = RegionSettings(layer1_per_class=128, layer2_per_class=32)
"""The Region Classifier's sizes for trajectory frames (thousands of views of 7 classes): 128 and 32
prototypes a class in layers 1 and 2, more than RegionSettings' default, chosen on held-out frames
past the borders (docs/guide/localisation.rst, "How the defaults were chosen")."""


def trajectory_region_classifier(robot: tuple, map="paper", seed: int = 0, tasks: int = 600,
                                 settings: RegionSettings | None = None, progress=None, view: str = "cameras") -> dict:
    """A Region Classifier trained where and how the coordinator asks for the class of region: on the
    frames the robot's own behaviours carry it across borders with (trajectory_frames, sensor noise
    on), its training, validation and test trajectories drawn apart (the test ones held out).

    The frames are recorded by a coordinator with the true class of region (region="truth") and the
    class of view from the cameras (``view``="truth": the same classes from the true depth, which
    renders only the frames, not every decision: fast), ``tasks`` tasks for training and tasks / 3 each for validation
    and test. Returns 'pim' (the robot's image module with this Region Classifier and, as its 1-NN
    baseline's codebook, the training frames), 'vote_confusion' (true class x class voted, counts, on
    the validation crossings: the observation model of the vote as the coordinator uses it), and
    the held-out figures: 'frames' / 'frames_baseline' (share of test frames right, Region Classifier
    / 1-NN), 'votes' / 'votes_baseline' (share of test crossings whose class as the coordinator
    takes it is right: the vote of region_frames frames with region_look "past_border", the one
    squared-up frame with "facing_in"), 'n_frames', 'n_crossings', 'n_train'.
    """
    from navmem_lab.experiments import nearest_neighbour_regions
    pim, learners = robot
    m = map if isinstance(map, Map) else load_map(map)
    check_range("trajectory_region_classifier", "tasks", tasks, 3, 100_000, integer=True)
    say = progress or (lambda message: None)
    names = classes_of_region(m)
    here = TrainedPIM(m, pim.region, pim.view, pim.baseline, pim.data, pim.seed, pim.cameras.settings)
    recorder = Coordinator(m, learners, PIMPerception(here, region="truth", view=view), seed=seed)
    k = recorder.settings.region_frames if recorder.settings.region_look == "past_border" else 1
    frames, views = {}, {}
    for split, count in zip(_SPLITS, (tasks, tasks // 3, tasks // 3)):
        with progress_bar(progress, count, f"map {m.name}, seed {seed}: {split} trajectories", "task") as bar:
            frames[split] = trajectory_frames(recorder, count, seed, split, done=bar.step)
        f = frames[split]
        views[split] = make_views_at(here.cameras, f["poses"], f["region"], f["place_class"],
                                     np.random.default_rng([seed, 22, _SPLITS.index(split)]), pim.data,
                                     pim.view.settings.rows)
        say(f"map {m.name}: {len(f['poses'])} {split} frames on the robot's trajectories")
    train = views["train"]
    s = settings or TRAJECTORY_REGION
    fewest = int(np.bincount(train.place_class)[np.unique(train.place_class)].min())
    if s.layer1_per_class is not None and s.layer1_per_class > fewest:      # a short run: no more than it has
        s = dataclasses.replace(s, layer1_per_class=fewest)
    rc = RegionClassifier.fit(train.images, train.place_class, np.random.default_rng([seed, 99]), s)
    module = TrainedPIM(m, rc, pim.view, (train.images, train.place_class), pim.data, seed, pim.cameras.settings)
    true, voted = frame_votes(frames["val"], rc.predict(views["val"].images), k)
    test, f = views["test"], frames["test"]
    read, near = rc.predict(test.images), nearest_neighbour_regions(train.images, train.place_class, test.images)
    vote_true, vote_rc = frame_votes(f, read, k)
    vote_near = frame_votes(f, near, k)[1]
    return {"pim": module, "vote_confusion": confusion_matrix(true, voted, len(names)),
            "frames": float(np.mean(read == test.place_class)),
            "frames_baseline": float(np.mean(near == test.place_class)),
            "votes": float(np.mean(vote_rc == vote_true)), "votes_baseline": float(np.mean(vote_near == vote_true)),
            "n_frames": len(test), "n_crossings": len(vote_true), "n_train": len(train)}


def with_trajectory_classifier(robot: tuple, map=None, tasks: int = 600, seed: int = 0, progress=None) -> tuple:
    """The robot (pim, learners) with the Region Classifier learned from squared-up looks along its own
    trajectories (trajectory_region_classifier, over ``tasks`` tasks, recorded with the true-depth
    classes of view) instead of entry views, and as its confusion the measured confusion of the class
    as the coordinator reads it: what the bundled robots ship (save_robot(..., region_from="trajectories")).
    Returns (pim, learners, the held-out figures)."""
    pim, learners = robot
    found = trajectory_region_classifier(robot, pim.map if map is None else map, seed, tasks, progress=progress,
                                         view="truth")
    module = found.pop("pim")
    module.confusion = found.pop("vote_confusion")
    return module, learners, found


def localisation_inputs(owner: str, maps, seeds, tasks: int, localise: int) -> tuple:
    """The checks localisation_figures makes before any work, also for `navmem localisation` before it
    loads its robot (``owner`` names the caller in an error): tasks and localise in range, seeds distinct
    integers >= 0, and every map loaded (a name, a file or a Map; one alone is a list of one), no map
    twice. Returns (the Maps, the seeds)."""
    check_range(owner, "tasks", tasks, 1, 100_000, integer=True)
    check_range(owner, "localise", localise, 1, 100_000, integer=True)
    if isinstance(seeds, (int, np.integer)):
        raise NavmemError(f"{owner}: seeds = {seeds!r} must be a list of seeds, e.g. range({seeds})")
    seeds = list(seeds)
    if not seeds:
        raise NavmemError(f"{owner}: no seeds given")
    for seed in seeds:
        check_range(owner, "seeds", seed, 0, None, integer=True)
    twice = sorted({seed for seed in seeds if seeds.count(seed) > 1})
    if twice:
        raise NavmemError(f"{owner}: seed {twice[0]} is given twice (its tasks would be pooled twice)")
    loaded = [m if isinstance(m, Map) else load_map(m) for m in ([maps] if isinstance(maps, (str, Map)) else maps)]
    if not loaded:
        raise NavmemError(f"{owner}: no maps given")
    names = [m.name for m in loaded]
    twice = [name for k, name in enumerate(names) if name in names[:k]]
    if twice:
        raise NavmemError(f"{owner}: map {twice[0]!r} is given twice (the figures are kept by map name)")
    return loaded, seeds


VIEW_SOURCES = ("trajectory", "entry")
"""Where the Region Classifier of localisation_figures learns from: frames on the robot's own
trajectories (trajectory_region_classifier) or views sampled on entering (train_pim's entry views)."""


LOCALISATION_SECONDS = (0.204, 35.0, 0.245, 19.0)
"""What `navmem localisation` took for one map and seed on the project's 2-core machine, idle, at
PROBE_SECONDS_PER_DECISION (the paper map, the bundled robot): (seconds a trajectory task of the Region
Classifier's frames, seconds to fit it and evaluate the module, seconds a navigation or localisation
task, seconds to train the image module on entry views instead, with --views entry: reproduce's 15.4 s
for the paper map's and 3.5 s for an evaluation). One map and seed took 279 s: 204 s of 1,000 trajectory
tasks, 35 s to fit and evaluate, 39 s of 160 tasks."""


def localisation_time(maps: int = 2, seeds: int = 3, tasks: int = 30, localise: int = 100, trajectory_tasks: int = 600,
                      views: str = "trajectory", per_decision: float | None = None) -> tuple:
    """(seconds, a line saying so) that localisation_figures will take here: LOCALISATION_SECONDS for
    ``maps`` x ``seeds`` runs of (trajectory_tasks for training and a third as many each for validation
    and test, or an image module on entry views) and 2 x ``tasks`` + ``localise`` tasks, scaled by a
    decision's time measured now (``per_decision``, default probe_rate()) against
    PROBE_SECONDS_PER_DECISION."""
    trajectory, fit, task, entry = LOCALISATION_SECONDS
    learn = (trajectory_tasks + 2 * (trajectory_tasks // 3)) * trajectory + fit if views == "trajectory" else entry
    what = f"{maps} map{'s' if maps > 1 else ''} x {seeds} seed{'s' if seeds > 1 else ''}"
    return scaled_estimate(maps * seeds * (learn + (2 * tasks + localise) * task), what, per_decision)


def localisation_figures(robot: tuple, maps=("paper", "paper-painted"), seeds=(0, 1, 2), tasks: int = 30,
                         localise: int = 100, per_region: int | None = None, progress=None,
                         views: str = "trajectory", trajectory_tasks: int = 600) -> dict:
    """The navigation and localisation figures of a trained robot (pim, learners; e.g. load_robot of
    the bundled one) on each map, over ``seeds``.

    For every seed and map: a Region Classifier trained with that seed (the robot's View Classifier
    kept), evaluated on held-out entry views beside the 1-NN baseline (evaluate_pim); with
    views="trajectory" (the default) it learns from the frames on ``trajectory_tasks`` of the
    robot's own trajectories, is measured on held-out ones (frames and votes, beside the 1-NN
    baseline: 'frames', 'frames_baseline', 'votes', 'votes_baseline') and the coordinator's
    observation model is the measured confusion of its vote; with views="entry" it learns from
    train_pim's entry views and the observation model is its single-frame confusion. ``tasks``
    navigation tasks from a known and from an unknown start, and ``localise`` localisation tasks,
    the class of region from the Region Classifier, the class of view from the cameras. Returns
    {map: {"seeds": [per-seed dict of evaluate_pim and summarise_tasks figures], "pooled": the
    figures of all seeds' tasks together}}. as_used (the share of the coordinator's readings of the
    class of region that were right) is None when it read none.

    Everything is checked before the first Region Classifier is trained: the counts and seeds
    (distinct integers >= 0), every map (no map twice: the figures are kept by its name), the
    per_region, and that the robot's behaviours can drive every map.
    """
    from navmem_lab.experiments import evaluate_pim
    pim, learners = robot
    loaded, seeds = localisation_inputs("localisation_figures", maps, seeds, tasks, localise)
    if views not in VIEW_SOURCES:
        raise NavmemError(f"localisation_figures: views = {views!r} is not one of " + ", ".join(VIEW_SOURCES))
    check_range("localisation_figures", "trajectory_tasks", trajectory_tasks, 3, 100_000, integer=True)
    data = PIMDataSettings() if per_region is None else PIMDataSettings(per_region=per_region)
    for m in loaded:                                      # a map the robot cannot drive fails now, not later
        Coordinator(m, learners, PIMPerception(pim, region="truth", view="cameras"))
    say = progress or (lambda message: None)
    if progress and not getattr(progress, "quiet", False):      # every check passed: the time the rest takes
        say(localisation_time(len(loaded), len(seeds), tasks, localise, trajectory_tasks, views)[1])
    out = {}
    for m in loaded:
        per_seed, pooled = [], {"known": [], "unknown": [], "localise": []}
        for seed in seeds:
            t0 = time.perf_counter()
            if views == "trajectory":
                on_paths = trajectory_region_classifier(robot, m, seed, trajectory_tasks, progress=progress)
                module, confusion = on_paths.pop("pim"), on_paths.pop("vote_confusion")
            else:
                trained = train_pim(m, seed=seed, data=data, camera=pim.cameras.settings)
                module, confusion, on_paths = with_region_classifier(pim, trained), None, {}
            ev = evaluate_pim(module, seed=seed + 1000, progress=progress)
            perceive = PIMPerception(module, region="pim", view="cameras")
            coordinator = Coordinator(m, learners, perceive, seed=seed, confusion=confusion)
            with progress_bar(progress, 2 * tasks + localise, f"map {m.name}, seed {seed}: navigation and "
                              "localisation tasks", "task") as bar:
                rows = {"known": navigation_tasks(coordinator, True, tasks, seed, bar.step),
                        "unknown": navigation_tasks(coordinator, False, tasks, seed, bar.step),
                        "localise": localisation_tasks(coordinator, localise, seed, bar.step)}
            for key, value in rows.items():
                pooled[key] += value
            reads = coordinator.reads
            per_seed.append({"seed": seed, "class_of_region": ev["class_of_region"], "baseline": ev["baseline"],
                             "as_used": float(np.mean([a == b for a, b in reads])) if reads else None,
                             "class_of_view": ev["class_of_view"], "seconds": time.perf_counter() - t0,
                             **on_paths,
                             **{key: summarise_tasks(value) for key, value in rows.items()}})
            s = per_seed[-1]
            paths = (f"on held-out trajectories {100 * s['votes']:.1f}% of crossings read right (1-NN "
                     f"{100 * s['votes_baseline']:.1f}%), " if on_paths else "")
            used = "-" if s["as_used"] is None else f"{100 * s['as_used']:.1f}%"
            say(f"map {m.name}, seed {seed}: {paths}entry views {100 * s['class_of_region']:.1f}% (1-NN "
                f"{100 * s['baseline']:.1f}%), as used {used}, known {100 * s['known']['success']:.0f}%, unknown "
                f"{100 * s['unknown']['success']:.0f}%, localised within the minimum + 2 in "
                f"{100 * s['localise']['localised_within']:.0f}% ({s['seconds']:.0f} s)")
        out[m.name] = {"seeds": per_seed, "pooled": {key: summarise_tasks(v) for key, v in pooled.items()}}
    return out


def _spread(seeds, get, scale=100.0, digits=1, unit="%") -> str:
    """mean (min-max) over seeds of get(seed figures) x scale, with its unit; a figure that is None (no task
    had it) is left out, the seeds that had one then counted; "-" when none had it."""
    values = [scale * v for v in (get(s) for s in seeds) if v is not None]
    if not values:
        return "-"
    text = f"{np.mean(values):.{digits}f} ({min(values):.{digits}f}-{max(values):.{digits}f}){unit}"
    return text if len(values) == len(seeds) else f"{text}, {len(values)} of {len(seeds)} seeds"


def _median(value) -> str:
    """A pooled median of crossings, "-" when None."""
    return "-" if value is None else f"{value:g}"


def format_localisation_figures(figures: dict) -> str:
    """The figures of localisation_figures as a Markdown table per map (mean and range over seeds, and the
    pooled tasks with their Wilson intervals)."""
    lines = []
    ci = lambda r: f"[{100 * r[0]:.0f}, {100 * r[1]:.0f}]"
    for name, f in figures.items():
        seeds, p = f["seeds"], f["pooled"]
        lines += [f"### map {name} ({len(seeds)} seeds: mean (min-max) over seeds; pooled with a Wilson 95% "
                  "interval)", "",
                  "| figure | over seeds | pooled |", "|---|---|---|",
                  *([f"| class of region right, held-out trajectory frames (noise on): one frame | "
                     f"{_spread(seeds, lambda s: s['frames'])} | "
                     f"1-NN {_spread(seeds, lambda s: s['frames_baseline'])} |",
                     f"| class of region right, held-out trajectories, as the coordinator reads it after a crossing | "
                     f"{_spread(seeds, lambda s: s['votes'])} | 1-NN {_spread(seeds, lambda s: s['votes_baseline'])} |"]
                    if "votes" in seeds[0] else []),
                  f"| class of region right (held-out entry views, noise on) | "
                  f"{_spread(seeds, lambda s: s['class_of_region'])} | |",
                  f"| 1-NN baseline, same views | {_spread(seeds, lambda s: s['baseline'])} | |",
                  f"| class of region as the coordinator used it | {_spread(seeds, lambda s: s['as_used'])} | |",
                  f"| class of view from the stereo pair = from the true depth | "
                  f"{_spread(seeds, lambda s: s['class_of_view'])} | |"]
        for key, what in (("known", "known start"), ("unknown", "unknown start")):
            q = p[key]
            lines.append(f"| navigation success, {what} | {_spread(seeds, lambda s, k=key: s[k]['success'])} | "
                         f"{100 * q['success']:.0f}% {ci(q['success_interval'])} of {q['tasks']} |")
            lines.append(f"| false arrivals (it stopped believing it was there), {what} | "
                         f"{_spread(seeds, lambda s, k=key: s[k]['false_arrivals'])} | "
                         f"{100 * q['false_arrivals']:.0f}% {ci(q['false_arrivals_interval'])} |")
            lines.append(f"| activations per task / shortest route, {what} | "
                         f"{_spread(seeds, lambda s, k=key: s[k]['activations'], 1, 2, '')} / "
                         f"{_spread(seeds, lambda s, k=key: s[k]['shortest'], 1, 2, '')} "
                         f"| within 1.5 x shortest + minimum: {100 * q['within_budget']:.0f}% |")
            if q.get("drivable") is not None:
                lines.append(f"| shortest route the behaviours can drive (no U-turn), {what} | "
                             f"{_spread(seeds, lambda s, k=key: s[k]['drivable'], 1, 2, '')} | within 1.5 x "
                             f"it + minimum: {100 * q['within_drivable_budget']:.0f}% |")
        q = p["localise"]
        lines += [f"| certain and right within the map's minimum + 2 crossings (far targets) | "
                  f"{_spread(seeds, lambda s: s['localise']['localised_within'])} | "
                  f"{100 * q['localised_within']:.0f}% {ci(q['localised_interval'])} of {q['tasks']} |",
                  f"| crossings until certain: median / the map's own minimum (median) | "
                  f"{_spread(seeds, lambda s: s['localise']['localised_median'], 1, 1, '')} / "
                  f"{_spread(seeds, lambda s: s['localise']['minimum_median'], 1, 1, '')} | "
                  f"{_median(q['localised_median'])} / "
                  f"{_median(q['minimum_median'])} ({q['never_localised']} never certain) |", ""]
    return "\n".join(lines)


# -- The upper level's memory, measured ------------------------------------------
# The same tasks, drawn uniformly over starts and targets, for the belief, a memoryless
# coordinator (the class of region it saw last, alone) and the belief with a compass.

UPPER_VARIANTS = {"belief": CoordinatorSettings(), "memoryless": CoordinatorSettings(memory=False),
                  "compass": CoordinatorSettings(compass=True)}
"""The upper levels compared on the same tasks: the paper's robot, one with no memory, one with a compass."""


def draw_tasks(map: Map, tasks: int, seed: int) -> list:
    """``tasks`` (start, side entered by, target) drawn uniformly: a start region, one of its sides,
    and a target among the other regions that a route reaches (random stream (seed, 31))."""
    rng = np.random.default_rng([seed, 31])
    out = []
    for _ in range(tasks):
        start = map.regions[rng.integers(len(map.regions))]
        hops = map.hops(start.label)
        targets = [r for r in map.regions if r is not start and r.label in hops]
        out.append((start.label, start.openings[rng.integers(len(start.openings))],
                    targets[rng.integers(len(targets))].label))
    return out


def run_tasks(coordinator: Coordinator, draws: list, known: bool, seed: int, minimum: dict | None = None) -> list:
    """Each drawn task through ``coordinator`` (task k's own random stream (seed, 32, k): every variant
    meets the same starting poses), a dict a task: start, entry, target, known, success, stopped,
    false_arrival (stopped elsewhere), timeout (never stopped), restarts, activations, crossings,
    localised, and, given the map's ``minimum`` ({place: crossings}), within (certain and right within
    minimum + 2 crossings)."""
    rows = []
    for k, (start, entry, target) in enumerate(draws):
        task = coordinator.navigate(start, target, known=known, entry=entry, rng=np.random.default_rng([seed, 32, k]))
        rows.append(_task_row(task, entry, 0 if known else (minimum or {}).get((start, entry))))
    return rows


def _share(rows, key) -> dict:
    n, k = len(rows), sum(bool(r[key]) for r in rows)
    return {"share": k / n, "interval": wilson_interval(k, n), "count": k, "of": n}


def summarise_upper(rows: list) -> dict:
    """success, false arrivals, time-outs and certain-within-minimum-+-2 (shares with Wilson 95%
    intervals), activations (mean with its t interval), restarts, and the median crossings until
    certain and right."""
    if not rows:
        raise NavmemError("no tasks to summarise")
    localised = [r["localised"] for r in rows if r["localised"] is not None]
    return {**{key: _share(rows, key) for key in ("success", "false_arrival", "timeout", "within")},
            "activations": mean_interval([r["activations"] for r in rows]),
            "restarts": float(np.mean([r["restarts"] for r in rows])),
            "localised_median": float(np.median(localised)) if localised else None, "tasks": len(rows)}


def paired_difference(a: list, b: list, key: str) -> tuple:
    """(mean, low, high) of a[k][key] - b[k][key] over the same tasks, with its t 95% interval."""
    if len(a) != len(b) or any((x["start"], x["target"]) != (y["start"], y["target"]) for x, y in zip(a, b)):
        raise NavmemError("paired_difference needs the same tasks in the same order")
    mean, _, low, high = mean_interval([float(x[key]) - float(y[key]) for x, y in zip(a, b)])
    return mean, low, high


def upper_level_figures(robot: tuple, map="paper", seeds=(0, 1, 2), tasks: int = 100, view: str = "cameras",
                        progress=None) -> dict:
    """The upper level of a trained robot (pim, learners: e.g. the bundled one), through its own image
    module (the class of region from its Region Classifier, observed through pim.confusion; the class of
    view from ``view``, "cameras" or "truth"), on ``tasks`` tasks a seed drawn uniformly (draw_tasks), the
    same tasks for every variant of UPPER_VARIANTS from unknown starts, the belief from known starts too,
    and the belief with perfect percepts (the true class of region). Returns {"map", "seeds", "rows":
    {variant: rows}, "summary": {variant: summarise_upper}, "reads": the share of the classes of region
    read right as the coordinator used them, "memory": belief - memoryless paired differences in
    success and activations, "compass": belief - compass, "yardstick": the mean crossings until the
    perfect-percept robot stopped at the target ('crossings') beside arrival_yardstick's expected
    crossings ('best') over the same tasks that succeeded ('tasks')}."""
    pim, learners = robot
    m = map if isinstance(map, Map) else load_map(map)
    check_range("upper_level_figures", "tasks", tasks, 1, 100_000, integer=True)
    say = progress or (lambda message: None)
    minimum = map_minimum(m)
    rows = {name: [] for name in (*UPPER_VARIANTS, "known", "perfect")}
    reads = []
    for seed in seeds:
        draws = draw_tasks(m, tasks, seed)
        for name in rows:
            perceive = PIMPerception(pim, region="truth" if name == "perfect" else "pim", view=view)
            settings = UPPER_VARIANTS.get(name, UPPER_VARIANTS["belief"])
            c = Coordinator(m, learners, perceive, settings, seed=seed)
            t0 = time.perf_counter()
            rows[name] += run_tasks(c, draws, name == "known", seed, minimum)
            if name not in ("perfect",):
                reads += c.reads
            done = summarise_upper(rows[name][-tasks:])
            say(f"map {m.name}, seed {seed}, {name}: success {100 * done['success']['share']:.0f}%, false arrivals "
                f"{100 * done['false_arrival']['share']:.0f}%, {done['activations'][0]:.1f} activations a task "
                f"({time.perf_counter() - t0:.0f} s)")
    best = arrival_yardstick(m)["expected"]
    pairs = [(r["crossings"], best.get(((r["start"], r["entry"]), r["target"]))) for r in rows["perfect"]
             if r["success"]]
    pairs = [(k, b) for k, b in pairs if b is not None]
    return {"map": m.name, "seeds": list(seeds), "rows": rows,
            "summary": {name: summarise_upper(r) for name, r in rows.items()},
            "yardstick": {"crossings": float(np.mean([k for k, _ in pairs])) if pairs else None,
                          "best": float(np.mean([b for _, b in pairs])) if pairs else None, "tasks": len(pairs)},
            "reads": float(np.mean([a == b for a, b in reads])) if reads else None,
            **{key: {k: paired_difference(rows["belief"], rows[other], k) for k in ("success", "activations")}
               for key, other in (("memory", "memoryless"), ("compass", "compass"))}}


def format_upper_level_figures(f: dict) -> str:
    """upper_level_figures as Markdown: a row a variant, and the paired differences."""
    pct = lambda s: f"{100 * s['share']:.1f}% [{100 * s['interval'][0]:.1f}, {100 * s['interval'][1]:.1f}]"
    names = {"belief": "belief, unknown start (the paper's robot: no compass)", "known": "belief, known start",
             "memoryless": "memoryless, unknown start", "compass": "belief with a compass, unknown start",
             "perfect": "belief, perfect percepts, unknown start"}
    n = f["summary"]["belief"]["tasks"]
    lines = [f"### map {f['map']}: the upper level on {n} tasks ({len(f['seeds'])} seeds), the same for every row",
             "", "| upper level | success | false arrivals | time-outs | activations a task | certain and right "
             "within the minimum + 2 | crossings until certain (median) |", "|---|---|---|---|---|---|---|"]
    for name, s in f["summary"].items():
        a = s["activations"]
        lines.append(f"| {names[name]} | {pct(s['success'])} | {pct(s['false_arrival'])} | {pct(s['timeout'])} | "
                     f"{a[0]:.2f} [{a[2]:.2f}, {a[3]:.2f}] | {pct(s['within'])} | "
                     f"{_median(s['localised_median'])} |")
    reads = "-" if f["reads"] is None else f"{100 * f['reads']:.1f}%"
    lines += ["", f"Classes of region read right as the coordinator used them: {reads}. The minimum is the map's "
              "(map_minimum): the crossings the best policy that does not know the truth needs, worst case, "
              "no compass.", ""]
    y = f["yardstick"]
    if y["best"] is not None:
        lines.append(f"- perfect percepts: {y['crossings']:.2f} crossings a task until it stopped at the target, "
                     f"against the exact yardstick's {y['best']:.2f} on the same {y['tasks']} tasks "
                     f"(arrival_yardstick: {y['crossings'] / y['best']:.2f} x)")
    for key, other in (("memory", "memoryless"), ("compass", "with a compass")):
        s, a = f[key]["success"], f[key]["activations"]
        lines.append(f"- belief minus {other}: success {100 * s[0]:+.1f} points [{100 * s[1]:+.1f}, "
                     f"{100 * s[2]:+.1f}], activations {a[0]:+.2f} [{a[1]:+.2f}, {a[2]:+.2f}] "
                     "(paired over the same tasks, t 95%)")
    return "\n".join(lines)


# -- The belief's cost on a big map ---------------------------------------------

def alike_maze(size: int = 48, seed: int = 0, loops: float = 0.05) -> Map:
    """A random maze of size x size alike regions (one palette): a spanning tree of the grid of tiles
    (a random depth-first walk) and ``loops`` x its size more openings, which close loops."""
    check_range("alike_maze", "size", size, 2, 100, integer=True)
    check_range("alike_maze", "loops", loops, 0.0, 1.0)
    rng = np.random.default_rng([seed, 41])
    steps = {"N": (-1, 0), "E": (0, 1), "S": (1, 0), "W": (0, -1)}
    opens = {(r, c): set() for r in range(size) for c in range(size)}

    def join(cell, side):
        dr, dc = steps[side]
        opens[cell].add(side)
        opens[(cell[0] + dr, cell[1] + dc)].add(OPPOSITE_SIDE[side])

    seen, stack = {(0, 0)}, [(0, 0)]
    while stack:
        cell = stack[-1]
        ways = [s for s, (dr, dc) in steps.items() if (cell[0] + dr, cell[1] + dc) in opens
                and (cell[0] + dr, cell[1] + dc) not in seen]
        if not ways:
            stack.pop()
            continue
        side = ways[rng.integers(len(ways))]
        join(cell, side)
        nxt = (cell[0] + steps[side][0], cell[1] + steps[side][1])
        seen.add(nxt)
        stack.append(nxt)
    walls = [(cell, s) for cell in opens for s in ("E", "S") if s not in opens[cell]
             and (cell[0] + steps[s][0], cell[1] + steps[s][1]) in opens]
    for k in rng.permutation(len(walls))[:round(loops * size * size)]:
        join(*walls[k])
    tile = {"".join(sorted(o)): t for t, (_, o) in TILES.items()}
    rows = ["".join(tile["".join(sorted(opens[(r, c)]))] for c in range(size)) for r in range(size)]
    return parse_map("layout:\n" + "\n".join(rows) + "\n\npalettes:\n* sand\n", name=f"alike-maze-{size}")


def bench_belief(size: int = 48, seed: int = 0, steps: int = 200, dense: bool = True) -> dict:
    """One belief step (predict by a relative exit, then update on a class of region) on
    alike_maze(size, seed): its median time over ``steps`` steps of a random walk, beside the dense
    places x places matrix of that move (its build time and memory; dense=False
    skips it). Returns places, regions, step_ms, dense_build_s, dense_mb."""
    m = alike_maze(size, seed)
    where = places(m)
    classes = classes_of_region(m)
    L = observation_model(np.eye(len(classes)), [classes.index(class_of_region(m, *x)) for x in where])
    belief = PlaceBelief(m, L)
    rng = np.random.default_rng([seed, 42])
    here = where[rng.integers(len(where))]
    belief.update(classes.index(class_of_region(m, *here)))
    times = []
    for _ in range(steps):
        ways = [x for x in RELATIVE_EXITS if exit_side(here[1], x) in m.region(here[0]).openings]
        exit = ways[rng.integers(len(ways))]
        side = exit_side(here[1], exit)
        here = (m.neighbours(here[0])[side].label, OPPOSITE_SIDE[side])
        t0 = time.perf_counter()
        belief.predict(exit)
        belief.update(classes.index(class_of_region(m, *here)))
        times.append(time.perf_counter() - t0)
    out = {"size": size, "regions": len(m.regions), "places": len(where), "step_ms": 1000 * float(np.median(times)),
           "dense_build_s": None, "dense_mb": 8 * len(where) ** 2 / 1e6}
    if dense:                                  # the same move as a dense matrix: T[j, i] = 1, j = M[i, k]
        t0 = time.perf_counter()
        T, column = np.zeros((len(where), len(where))), belief.moves[:, RELATIVE_EXITS.index("straight")]
        T[column[column >= 0], np.flatnonzero(column >= 0)] = 1.0
        out["dense_build_s"] = time.perf_counter() - t0
    return out


def format_bench_belief(r: dict) -> str:
    """bench_belief's figures, one line each."""
    dense = "" if r["dense_build_s"] is None else f"; building it takes {r['dense_build_s']:.2f} s"
    return (f"belief over places on a random {r['size']}x{r['size']} alike maze ({r['regions']} regions, "
            f"{r['places']} places): one step (predict + update) {r['step_ms']:.2f} ms, median\n"
            f"the dense places x places matrix of one move would hold {r['dense_mb']:.0f} MB{dense}")
