"""navmem_lab.benchmarks: speed figures, and the soak test.

bench() measures physics steps and rendered stereo steps a second; bench_batch() robot-steps a
second against the number of robots stepped at once (navmem_lab.batched.Robots beside a loop of Worlds);
bench_batch_clear() the same far from every wall; bench_floor() what the parts of a stereo step
that cannot be skipped cost; bench_vector_env() the native vector env beside Gymnasium's
SyncVectorEnv; bench_fast_paths() the block matching's two paths, each beside the other; bench_pim()
the image module's training time and stereo pairs a second (beside the 1-NN baseline); bench_sweep()
the speed-up of a sweep on more worker processes; bench_report() all of them, which the format_*
functions print. soak()
drives a robot for a million steps and checks, as it goes, that nothing breaks (soak_problem: no
NaN, never inside a wall, images sound, no memory leak).

Uses from navmem.py: load_map (1. Map), World and its physics (2. World and robot), the stereo
cameras and cast_rays (3), grey_levels, column_disparities and the PIM's perception (4); from the lab:
train_pim (training).
"""

from __future__ import annotations

import contextlib
import math
import os
import statistics
import sys
import time
from collections.abc import Sequence

import numpy as np

from navmem import (
    ACTIONS,
    NO_CONTACT,
    Map,
    NavmemError,
    ViewSettings,
    World,
    check_range,
    column_disparities,
    grey_levels,
    load_map,
    split_rgb,
)
from navmem_lab.batched import Robots, render_many
from navmem_lab.experiments import nearest_neighbour_regions
from navmem_lab.progress import progress_bar
from navmem_lab.sweeps import SweepSpec, local_executor, sweep
from navmem_lab.training import PIMDataSettings, train_pim


def bench_pim(map="paper", seed: int = 0, per_region: int | None = None, pairs: int = 1000,
              progress=None) -> dict:
    """Time to train a module, and classification rates [stereo pairs/s], measured in one run.

    Rates are for already rendered 100x100 pairs (rendering is the cameras' cost, not the
    module's), best of three runs each: 'region+view' is the whole classify of a batch of
    ``pairs`` (reduction, both classifiers, block matching); 'per_pair' the same, a pair a call
    (the obvious loop; the tests check that both give the same classes); 'perception'
    both classifiers and the block matching from the batch's reduced images and strips (no
    reduction), 'region' and 'view' each alone; 'baseline' the 1-NN baseline on the same pairs
    (its reduction included).
    """
    check_range("bench_pim", "pairs", pairs, 1, 100_000, integer=True)
    data = PIMDataSettings(**({} if per_region is None else {"per_region": per_region}))
    pim = train_pim(map, seed, data, progress=progress)
    rng = np.random.default_rng([seed, 7])
    world = World(pim.map, camera=pim.cameras.settings, seed=0)
    views = [pim.cameras.render(world.random_pose(rng=rng)) for _ in range(pairs)]
    left, right = np.stack([v.left for v in views]), np.stack([v.right for v in views])
    few = min(pairs, 100)

    def rate(f, n=pairs):
        best = math.inf
        for _ in range(3):
            t = time.perf_counter()
            f()
            best = min(best, time.perf_counter() - t)
        return n / best

    def baseline():
        images = pim.prepare(left, right)[0]
        nearest_neighbour_regions(*pim.baseline, images)

    images, strips = pim.prepare(left, right)
    return {"data_seconds": pim.timings["data"], "fit_seconds": pim.timings["fit"],
            "region+view": rate(lambda: pim.classify(left, right)),
            "per_pair": rate(lambda: [pim.classify(left[k], right[k]) for k in range(few)], few),
            "perception": rate(lambda: (pim.region.predict(images), pim.view.predict(pim.profiles(strips)))),
            "region": rate(lambda: pim.region.predict(images)),
            "view": rate(lambda: pim.view.predict(pim.profiles(strips))),
            "baseline": rate(baseline)}


def _warm_worker(seconds: float) -> int:
    """A task that keeps a worker busy for a moment, and says which process it is (bench_sweep
    starts every worker with it before the clock starts)."""
    time.sleep(seconds)
    return os.getpid()


def bench_sweep(workers: Sequence[int] = (1, 2), repeats: int = 1, seeds: int = 10, iterations: int = 1000,
                behaviours: Sequence[str] = ("cross_corridor",), progress=None) -> dict:
    """Runs per minute of one small sweep (the dyna ablation) with each number of local worker
    processes (the median of ``repeats``), and the speed-up of the most workers over the fewest.

    Every pool is started and has imported navmem before the clock starts: the
    figures are of the runs, not of starting processes. The pools take turns,
    repeat after repeat, so that a machine whose load changes weighs on each alike.
    """
    check_range("bench_sweep", "repeats", repeats, 1, 100, integer=True)
    spec = SweepSpec("dyna", behaviours=tuple(behaviours), seeds=seeds, iterations=iterations, tests=10)
    say = progress or (lambda message: None)
    rates = {n: [] for n in workers}
    with contextlib.ExitStack() as stack:
        pools = {n: stack.enter_context(local_executor(n)) for n in workers}
        for n, pool in pools.items():
            while len(set(pool.map(_warm_worker, [0.2] * n))) < n:    # until every worker has answered
                pass
        for k in range(repeats):
            for n, pool in pools.items():
                t = time.perf_counter()
                result = sweep(spec, executor=pool)
                rates[n].append(len(result.rows) / ((time.perf_counter() - t) / 60))
                say(f"repeat {k + 1}/{repeats}, {n} worker{'s' if n > 1 else ''}: {rates[n][-1]:.1f} runs/minute")
    median = {n: statistics.median(r) for n, r in rates.items()}
    return {"runs": len(spec.runs()), "spec": spec, "rates": median, "all_rates": rates,
            "speedup": median[max(workers)] / median[min(workers)]}


def pillow_reduce(image: np.ndarray, size: int = 10) -> np.ndarray:
    """The previous StereoCameras.reduce, which bench times beside the present one: Pillow's bilinear
    resize of (..., H, W, 3) uint8 images to (..., size, size, 3), one image at a time."""
    from PIL import Image
    image = np.asarray(image)
    flat = image.reshape(-1, *image.shape[-3:])
    out = np.stack([np.asarray(Image.fromarray(one).resize((size, size), Image.BILINEAR)) for one in flat])
    return out.reshape(*image.shape[:-3], size, size, 3)


def _stereo_step(world: World, action: int, reduce=None) -> None:
    """One stereo step: the physics, both cameras rendered, both images reduced (by the cameras'
    reduce, or ``reduce``), RGB split."""
    world.step(action)
    cams = world.cameras
    reduce = reduce or cams.reduce
    view = cams.render(world.pose)
    split_rgb(reduce(view.left))
    split_rgb(reduce(view.right))


def bench(map_name: str = "paper", repeats: int = 5, physics_steps: int = 20000,
          stereo_steps: int = 1500, seed: int = 0) -> dict:
    """Steps per second of the physics alone and of a full stereo step (median of repeats): a physics
    step, both cameras rendered at 100x100, the pair reduced to 10x10 and split into RGB planes;
    'stereo_pillow' the same step with the previous reduction (pillow_reduce), taking turns."""
    check_range("bench", "repeats", repeats, 1, 100, integer=True)
    check_range("bench", "physics_steps", physics_steps, 1, None, integer=True)
    check_range("bench", "stereo_steps", stereo_steps, 1, physics_steps, integer=True)
    world = World(map_name, seed=seed)
    actions = [int(a) for a in np.random.default_rng(seed).integers(len(ACTIONS), size=physics_steps)]
    physics, stereo, previous = [], [], []
    for _ in range(repeats):
        t = time.perf_counter()
        for a in actions:
            world.step(a)
        physics.append(physics_steps / (time.perf_counter() - t))
        for rates, reduce in ((stereo, None), (previous, pillow_reduce)):
            t = time.perf_counter()
            for a in actions[:stereo_steps]:
                _stereo_step(world, a, reduce)
            rates.append(stereo_steps / (time.perf_counter() - t))
    return {"physics": statistics.median(physics), "stereo": statistics.median(stereo),
            "stereo_pillow": statistics.median(previous)}


def bench_floor(map_name: str = "paper", steps: int = 500, repeats: int = 5, seed: int = 0) -> dict:
    """What the parts of a stereo step that no renderer of these images can skip cost, in
    microseconds a step (best of ``repeats`` over ``steps`` poses of random driving), beside the
    whole step: 'physics' (World.step), 'rays' (cast_rays of the pair's 2 x 100 rays), 'gather'
    (one np.take of a precomputed colour index per pixel, the 20,000 of a pair: the least
    that composing the images can cost), 'reduce' (StereoCameras.reduce of both images), 'pillow' (the
    previous reduction, Pillow's resize: pillow_reduce) and 'step' (bench's stereo step). 'floor' is
    physics + rays + gather + reduce: no stereo step built from these parts is quicker, even if
    everything else cost nothing.
    """
    from navmem import cast_rays
    check_range("bench_floor", "steps", steps, 1, None, integer=True)
    check_range("bench_floor", "repeats", repeats, 1, 100, integer=True)
    world = World(map_name, seed=seed)
    cams, m = world.cameras, world.map
    actions = [int(a) for a in np.random.default_rng(seed).integers(len(ACTIONS), size=steps)]
    poses = []
    for a in actions:
        world.step(a)
        poses.append(world.pose)
    views = [cams.render(p) for p in poses[:8]]
    index = np.random.default_rng(seed).integers(0, len(cams.colour_table), size=(2, *views[0].left.shape[:2]))

    def physics():
        for a in actions:
            world.step(a)

    def rays():
        for p in poses:
            cast_rays(m.grid, m.settings.cell_size, *cams.rays(p))

    def gather():
        for _ in poses:
            np.take(cams.colour_table, index)

    def reduce():
        for k in range(len(poses)):
            v = views[k % len(views)]
            cams.reduce(v.left)
            cams.reduce(v.right)

    def pillow():
        for k in range(len(poses)):
            v = views[k % len(views)]
            pillow_reduce(v.left)
            pillow_reduce(v.right)

    def step():
        for a in actions:
            _stereo_step(world, a)

    parts = (("physics", physics), ("rays", rays), ("gather", gather), ("reduce", reduce), ("pillow", pillow),
             ("step", step))
    best = dict.fromkeys(dict(parts), math.inf)
    for _ in range(repeats):
        for key, f in parts:
            t = time.perf_counter()
            f()
            best[key] = min(best[key], (time.perf_counter() - t) / steps * 1e6)
    best["floor"] = best["physics"] + best["rays"] + best["gather"] + best["reduce"]
    return best


def bench_batch(map_name: str = "paper", sizes: Sequence[int] = (1, 4, 16, 64, 256), steps: int = 100,
                rendered_steps: int = 256, repeats: int = 3, seed: int = 0) -> dict:
    """Robot-steps per second against the batch size B: Robots (B robots a call) beside
    B Worlds stepped in a Python loop, for the physics alone and with both cameras rendered and
    reduced (both by the cameras' own reduction).

    The physics runs ``steps`` steps of random actions at every B, from random poses: long
    enough for the robots to meet the walls as often as random driving does (about half the
    robot-steps end in contact and a quarter blocked, which World makes dearer: its halvings).
    The rendered figures take rendered_steps robot-steps. Each figure is the best of ``repeats``,
    the two ways taking turns. Returns {B: {"physics": ..., "physics_loop": ..., "rendered": ...,
    "rendered_loop": ... [robot-steps/s], "blocked": ..., "contact": ... [fractions of the
    robot-steps]}}.
    """
    check_range("bench_batch", "repeats", repeats, 1, 100, integer=True)
    check_range("bench_batch", "steps", steps, 1, None, integer=True)
    out = {}
    for B in sizes:
        check_range("bench_batch", "B", B, 1, 100_000, integer=True)
        out[B] = _bench_batch_of(map_name, B, steps, max(1, rendered_steps // B), repeats, seed)
    return out


def _bench_batch_of(map_name, B: int, n: int, nr: int, repeats: int, seed: int) -> dict:
    """bench_batch's figures for one batch size B: n batch steps of physics, nr rendered."""
    robots = Robots(map_name, B, seed=seed)
    start = robots.poses.copy()
    worlds = [World(robots.map, pose=p) for p in start]
    cams = robots.world.cameras
    acts = np.random.default_rng([seed, B]).integers(len(ACTIONS), size=(n, B))
    lists = acts.tolist()
    best = dict.fromkeys(("physics", "physics_loop", "rendered", "rendered_loop"), 0.0)
    met = {"blocked": 0, "contact": 0}

    def rate(key, f, steps):
        t = time.perf_counter()
        f()
        best[key] = max(best[key], steps * B / (time.perf_counter() - t))

    def batch():
        robots.reset(start)
        met["blocked"] = met["contact"] = 0
        for a in acts:
            s = robots.step(a)
            met["blocked"] += int(s.blocked.sum())
            met["contact"] += int((s.class_of_contact != NO_CONTACT).sum())

    def loop():
        for w, p in zip(worlds, start):
            w.reset(p)
        for a in lists:
            for w, ak in zip(worlds, a):
                w.step(ak)

    def batch_rendered():
        for a in acts[:nr]:
            robots.step(a)
            cams.reduce(np.stack([np.stack(v[:2]) for v in render_many(cams, robots.poses)]))

    def loop_rendered():
        for a in lists[:nr]:
            for w, ak in zip(worlds, a):
                w.step(ak)
                view = cams.render(w.pose)
                cams.reduce(view.left)
                cams.reduce(view.right)

    for _ in range(repeats):
        rate("physics", batch, n)
        rate("physics_loop", loop, n)
        rate("rendered", batch_rendered, nr)
        rate("rendered_loop", loop_rendered, nr)
    return {**best, "blocked": met["blocked"] / (n * B), "contact": met["contact"] / (n * B)}


def bench_batch_clear(map_name: str = "paper", B: int = 64, steps: int = 20, repeats: int = 5,
                      seed: int = 0) -> dict:
    """Robot-steps per second of B robots far from every wall, each turning on the spot, as
    Robots and as a loop of Worlds, best of ``repeats``: the batch's quickest case (no
    exact wall or contact test is ever needed), beside bench_batch's random driving."""
    check_range("bench_batch_clear", "B", B, 1, 100_000, integer=True)
    check_range("bench_batch_clear", "steps", steps, 1, None, integer=True)
    check_range("bench_batch_clear", "repeats", repeats, 1, 100, integer=True)
    robots = Robots(map_name, B, seed=seed)
    poses = []
    for _ in range(1000 * B):                        # poses whose fine square is clear of reach
        p = robots.world.random_pose()
        if robots.clearance_classes(np.array([p[0]]), np.array([p[1]]))[0] == 0:
            poses.append(p)
            if len(poses) == B:
                break
    else:
        raise NavmemError(f"bench_batch_clear: map {robots.map.name!r} has too few poses far from every wall "
                          f"({len(poses)} of {B} in {1000 * B} tries)")
    worlds = [World(robots.map, pose=p) for p in poses]
    spin = list(ACTIONS).index("spin_left")
    acts = np.full(B, spin)
    best = {"physics": 0.0, "physics_loop": 0.0}
    for _ in range(repeats):
        robots.reset(poses)
        t = time.perf_counter()
        for _ in range(steps):
            robots.step(acts)
        best["physics"] = max(best["physics"], steps * B / (time.perf_counter() - t))
        t = time.perf_counter()
        for _ in range(steps):
            for w in worlds:
                w.step(spin)
        best["physics_loop"] = max(best["physics_loop"], steps * B / (time.perf_counter() - t))
    return best


def bench_fast_paths(map_name: str = "paper", pairs: int = 512, repeats: int = 5, seed: int = 0) -> dict:
    """What navmem.py's one remaining speed-only path buys, in one run, against the plain path beside it:
    the block matching of column_disparities, which takes every disparity at once for a few strips
    and one disparity at a time over a batch. Stereo pairs per second of block matching on the View
    Classifier's strips of rendered views, one pair a call and ``pairs`` a call, each way (best of
    ``repeats``, the ways taking turns): {"one": {"chosen", "other"}, "batch": {"chosen", "other"}}.
    (The lab's own batched paths, Robots and render_many, are bench_batch's.)"""
    check_range("bench_fast_paths", "pairs", pairs, 16, 100_000, integer=True)
    check_range("bench_fast_paths", "repeats", repeats, 1, 100, integer=True)
    world = World(map_name, seed=seed)
    cams, (a, b) = world.cameras, ViewSettings().rows
    views = [cams.render(world.random_pose()) for _ in range(pairs)]
    strips = np.stack([np.stack([grey_levels(v.left[a:b]), grey_levels(v.right[a:b])]) for v in views])
    few = strips[:1]
    ways = {("one", "chosen"): lambda: [column_disparities(few) for _ in range(64)],
            ("one", "other"): lambda: [column_disparities(few, at_once=False) for _ in range(64)],
            ("batch", "chosen"): lambda: column_disparities(strips),
            ("batch", "other"): lambda: column_disparities(strips, at_once=True)}
    best = dict.fromkeys(ways, 0.0)
    for _ in range(repeats):
        for key, f in ways.items():
            t = time.perf_counter()
            f()
            best[key] = max(best[key], (64 if key[0] == "one" else pairs) / (time.perf_counter() - t))
    return {size: {way: best[(size, way)] for way in ("chosen", "other")} for size in ("one", "batch")}


def bench_vector_env(num_envs: int = 64, steps: int = 20, repeats: int = 3, seed: int = 0) -> dict | None:
    """Env-steps per second of navmem/Paper-v0 as the native vector env ('vector') and as
    Gymnasium's SyncVectorEnv over ``num_envs`` single envs ('sync'), taking turns, best of
    ``repeats``; None without gymnasium."""
    try:
        import gymnasium

        import navmem_lab.envs  # noqa: F401  (registers the ids)
    except (ImportError, NavmemError):
        return None
    envs = {mode: gymnasium.make_vec("navmem/Paper-v0", num_envs=num_envs, vectorization_mode=mode)
            for mode in ("vector_entry_point", "sync")}
    acts = np.random.default_rng(seed).integers(len(ACTIONS), size=(steps, num_envs))
    best = {"vector": 0.0, "sync": 0.0}
    for env in envs.values():
        env.reset(seed=seed)
    for _ in range(repeats):
        for env, key in zip(envs.values(), best):
            t = time.perf_counter()
            for a in acts:
                env.step(a)
            best[key] = max(best[key], steps * num_envs / (time.perf_counter() - t))
    for env in envs.values():
        env.close()
    return best


def bench_env(steps: int = 300, repeats: int = 3, seed: int = 0) -> dict | None:
    """Env-steps per second of one navmem/Paper-v0 (gymnasium.make, random actions), best of
    ``repeats``, the ways taking turns: 'small' observing the paper's 10x10 images, 'small_pillow' the
    same with the previous reduction (pillow_reduce), 'full' with image_size=100; and, when they are
    installed (never a dependency), 'minigrid' (MiniGrid FourRooms, RGB 56x56 partial view) and
    'miniworld' (Miniworld Hallway, one 100x100 camera), else None. None without gymnasium."""
    check_range("bench_env", "steps", steps, 1, None, integer=True)
    check_range("bench_env", "repeats", repeats, 1, 100, integer=True)
    try:
        import gymnasium

        import navmem_lab.envs  # noqa: F401  (registers the ids)
    except (ImportError, NavmemError):
        return None
    envs = {"small": gymnasium.make("navmem/Paper-v0"), "small_pillow": gymnasium.make("navmem/Paper-v0"),
            "full": gymnasium.make("navmem/Paper-v0", image_size=100)}
    envs["small_pillow"].unwrapped.world.cameras.reduce = pillow_reduce      # this one env's cameras only
    for key, make in (("minigrid", _minigrid), ("miniworld", _miniworld)):
        try:
            envs[key] = make(gymnasium)
        except Exception:                       # not installed, or it cannot start here (no display, ...)
            envs[key] = None
    best = dict.fromkeys(envs, 0.0)
    for env in envs.values():
        if env is not None:
            env.reset(seed=seed)
            env.action_space.seed(seed)
    for _ in range(repeats):
        for key, env in envs.items():
            if env is None:
                continue
            acts = [env.action_space.sample() for _ in range(steps)]
            t = time.perf_counter()
            for a in acts:
                if any(env.step(a)[2:4]):
                    env.reset()
            best[key] = max(best[key], steps / (time.perf_counter() - t))
    for env in envs.values():
        if env is not None:
            env.close()
    return {k: (best[k] if envs[k] is not None else None) for k in envs}


def _minigrid(gymnasium):
    """MiniGrid's FourRooms observed as RGB pixels (its partial 7x7-tile view, 56x56)."""
    from minigrid.wrappers import RGBImgPartialObsWrapper
    return RGBImgPartialObsWrapper(gymnasium.make("MiniGrid-FourRooms-v0"))


def _miniworld(gymnasium):
    """Miniworld's Hallway through one 100x100 camera."""
    import miniworld  # noqa: F401  (registers the ids)
    return gymnasium.make("MiniWorld-Hallway-v0", obs_width=100, obs_height=100)


def _rss_bytes() -> int:
    """The memory the process holds now [bytes] (its resident set; the peak where /proc is missing)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        import resource  # macOS: ru_maxrss in bytes, Linux: in KiB
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak if sys.platform == "darwin" else peak * 1024


SOAK_CHECKS = {"finite": "no NaN", "walls": "never inside a wall", "cameras": "images and depths sound",
               "memory": "memory flat"}
"""The checks of a soak run: key -> what it makes sure of."""


def soak_problem(world: World) -> tuple | None:
    """What is wrong with the robot's pose, as (check, message), or None.

    check "finite": a coordinate is NaN or infinite, or the heading is outside
    [-pi, pi]; check "walls": the robot is inside a wall, measured independently of
    the physics' own test: the centre on a wall cell, or World.clearance (the
    distance from the body to the nearest wall cell, negative when the disk
    overlaps one) below -1e-9 m.
    """
    x, y, theta = world.pose
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
        return "finite", f"the pose ({x}, {y}, {theta}) is not finite"
    if not -math.pi <= theta <= math.pi:
        return "finite", f"the heading {theta} rad is outside [-pi, pi]"
    depth = world.clearance(limit=0.0)                    # 0 unless a wall cell overlaps the disk
    if world.map.is_wall(x, y) or depth < -1e-9:
        return "walls", f"the robot at ({x:.4f} m, {y:.4f} m) is {max(0.0, -depth):.2e} m inside a wall"
    return None


def soak(map_name: str = "paper", physics_steps: int = 1_000_000, rendered_steps: int = 100_000, seed: int = 0,
         reset_every: int = 5000, max_growth: int = 32 * 2 ** 20, world: World | None = None,
         progress=None) -> dict:
    """A long run of random actions that checks, at every step, that nothing has gone wrong.

    physics_steps steps of the physics alone, then rendered_steps steps that also
    render both cameras, reduce and split the images. Actions are drawn uniformly
    (seeded), and every reset_every steps the robot is put at a random free pose, so
    that the whole map is driven through. Checked at every step: the pose is finite
    and the robot is not inside a wall (soak_problem); rendered, the images are
    uint8 of the right shape and every column's depth is finite and positive.
    Memory (the resident set) is sampled 100 times a phase; the phase fails if it
    ever holds more than max_growth [bytes] above its level at 10% of the phase
    (after the caches have filled). ``world`` replaces the map's own World (the
    tests give it a broken one); ``progress(message)`` reports every 5%.

    Returns the figures: per phase steps, seconds, rate [steps/s] and memory
    (start, baseline, peak, end [bytes]); blocked and contact steps; the closest
    the body came to a wall [m]; failures, the number of failures of each check
    of SOAK_CHECKS; problems, the first 10 failures said in words; and ok, True
    when every check passed.
    """
    check_range("soak", "physics_steps", physics_steps, 1, None, integer=True)
    check_range("soak", "rendered_steps", rendered_steps, 0, None, integer=True)
    check_range("soak", "seed", seed, 0, None, integer=True)
    check_range("soak", "reset_every", reset_every, 1, None, integer=True)
    check_range("soak", "max_growth", max_growth, 0, None, integer=True)
    world = world or World(map_name, seed=seed)
    cams = world.cameras
    shape = (cams.settings.height, cams.settings.width, 3)
    rng = np.random.default_rng([seed, 11])                # the actions' own stream
    problems, failures = [], dict.fromkeys(SOAK_CHECKS, 0)
    out = {"map": world.map.name, "seed": seed, "blocked": 0, "contacts": 0, "closest": math.inf}

    def fail(check, what):
        failures[check] += 1
        if len(problems) < 10:
            problems.append(what)

    for phase, n in (("physics", physics_steps), ("rendered", rendered_steps)):
        if n == 0:
            continue
        every = max(1, n // 100)
        memory = {"start": _rss_bytes()}
        samples = []
        bar = progress_bar(progress, n, f"soak: {phase}", "step")
        t0 = time.perf_counter()
        for k in range(n):
            if k % 4096 == 0:
                actions = rng.integers(len(ACTIONS), size=4096).tolist()
            if k and k % reset_every == 0:
                world.reset()
            step = world.step(actions[k % 4096])
            out["blocked"] += step.blocked
            out["contacts"] += step.class_of_contact != NO_CONTACT
            problem = soak_problem(world)
            if problem is None and phase == "rendered":
                view = cams.render(world.pose)
                if (view.left.shape != shape or view.left.dtype != np.uint8 or view.right.shape != shape
                        or not (np.isfinite(view.depth_left).all() and (view.depth_left > 0).all()
                                and np.isfinite(view.depth_right).all() and (view.depth_right > 0).all())):
                    problem = "cameras", "the cameras gave a wrong image or a depth that is not finite and positive"
                split_rgb(cams.reduce(view.left))
                split_rgb(cams.reduce(view.right))
            if problem is not None:
                fail(problem[0], f"{phase} step {k + 1:,}: {problem[1]}")
                world.reset()                               # and go on from a good pose
            elif step.blocked or k % 64 == 0:                 # blocked: as close as it gets
                out["closest"] = min(out["closest"], world.clearance(limit=0.5))
            if k % every == every - 1 or k == n - 1:
                samples.append(_rss_bytes())
                rate = (k + 1) / (time.perf_counter() - t0)
                bar.step(f"{rate:,.0f} steps/s, memory {samples[-1] / 2 ** 20:.1f} MB, "
                         f"{sum(failures.values())} failures" if len(samples) % 5 == 0 else None,
                         k + 1 - bar.n)
        bar.close()
        seconds = time.perf_counter() - t0
        memory.update(baseline=samples[len(samples) // 10], peak=max(samples), end=samples[-1])
        growth = memory["peak"] - memory["baseline"]
        if growth > max_growth:
            fail("memory", f"{phase}: memory grew by {growth / 2 ** 20:.1f} MB, more than "
                 f"{max_growth / 2 ** 20:.1f} MB (from {memory['baseline'] / 2 ** 20:.1f} MB at 10% of the "
                 f"phase to {memory['peak'] / 2 ** 20:.1f} MB)")
        out[phase] = {"steps": n, "seconds": seconds, "rate": n / seconds, "memory": memory, "growth": growth}
    out.update(failures=failures, problems=problems, ok=not any(failures.values()))
    return out


def format_soak(r: dict) -> str:
    """soak()'s figures as `navmem bench --soak` prints them: each phase's rate and memory, the walls
    met, and every check, ok or how often it failed (with the first problems found)."""
    mb = lambda v: f"{v / 2 ** 20:.1f} MB"
    lines = [f"soak on map {r['map']!r}, seed {r['seed']}: random actions, a random free pose every 5000 steps"]
    for phase in ("physics", "rendered"):
        if phase in r:
            p, m = r[phase], r[phase]["memory"]
            lines.append(f"{phase}: {p['steps']:,} steps in {p['seconds']:.1f} s ({p['rate']:,.0f} steps/s); memory "
                         f"{mb(m['start'])} at the start, {mb(m['baseline'])} at 10%, {mb(m['peak'])} at the peak, "
                         f"{mb(m['end'])} at the end")
    steps = sum(r[phase]["steps"] for phase in ("physics", "rendered") if phase in r)
    lines.append(f"steps stopped by a wall: {r['blocked']:,}; steps ending with a contact sensor on: "
                 f"{r['contacts']:,} (of {steps:,}); the body came within {r['closest']:.1e} m of a wall")
    for check, what in SOAK_CHECKS.items():
        n = r["failures"][check]
        lines.append(f"{what}: {'ok' if not n else f'FAILED {n:,} times'}")
    return "\n".join(lines + [f"  {problem}" for problem in r["problems"]])


def format_bench_sweep(r: dict) -> str:
    """bench_sweep()'s figures as `navmem bench --sweep` prints them: runs per minute with each number
    of workers, and the speed-up."""
    spec, (fewest, most) = r["spec"], (min(r["rates"]), max(r["rates"]))
    lines = [f"sweep of {r['runs']} runs ({spec.experiment} ablation of {', '.join(spec.behaviours)}, "
             f"{spec.iterations} decisions and {spec.tests} tests a run), median of {len(r['all_rates'][fewest])}:"]
    lines += [f"  {n} local worker{'s' if n > 1 else ''}: {rate:.1f} runs/minute" for n, rate in r["rates"].items()]
    return "\n".join(lines + [f"  speed-up {most} over {fewest}: {r['speedup']:.2f}x"])


def format_pim_bench(r: dict) -> str:
    """bench_pim()'s figures as `navmem pim bench` prints them."""
    return "\n".join([
        f"training: {r['data_seconds'] + r['fit_seconds']:.1f} s (views {r['data_seconds']:.1f} s, "
        f"fitting {r['fit_seconds']:.1f} s)",
        f"region+view: {r['region+view']:,.0f} stereo pairs/s ({r['per_pair']:,.0f} a pair a call); "
        f"from reduced images and strips {r['perception']:,.0f} /s",
        f"region alone (reduced views): {r['region']:,.0f} /s; view alone (strips): {r['view']:,.0f} /s",
        f"1-NN baseline (region only): {r['baseline']:,.0f} stereo pairs/s"])


def bench_report(map_name: str = "paper", repeats: int = 5, progress=None) -> dict:
    """Every figure of `navmem bench`, measured in one run: {"stereo": bench(), "batch": bench_batch(),
    "clear": bench_batch_clear(), "floor": bench_floor(), "env": bench_env(), "vector" and "vector64":
    bench_vector_env() of 16 and 64 envs (those three None without gymnasium), "fast_paths":
    bench_fast_paths(), "pim": bench_pim() on a small module}."""
    say = progress or (lambda message: None)
    few = min(repeats, 3)
    map_name = map_name if isinstance(map_name, Map) else load_map(map_name)     # a bad map: said before any work
    say("timing the physics and the stereo step ...")
    figures = {"stereo": bench(map_name, repeats=repeats)}
    say("timing robots stepped at once ...")
    figures.update(batch=bench_batch(map_name, repeats=few), clear=bench_batch_clear(map_name, repeats=few))
    say("timing the parts of a stereo step ...")
    figures["floor"] = bench_floor(map_name, repeats=few)
    say("timing one environment and the vector env at 16 and 64 ...")
    figures.update(env=bench_env(repeats=few), vector=bench_vector_env(16, repeats=few))
    figures["vector64"] = bench_vector_env(64, repeats=few)
    say("timing the block matching's two paths ...")
    figures["fast_paths"] = bench_fast_paths(map_name, repeats=few)
    say("training a small image module for its rates ...")
    figures["pim"] = bench_pim(map_name, per_region=20, pairs=512)
    return figures


def format_bench(figures: dict) -> str:
    """bench_report()'s figures as `navmem bench` prints them, each beside the plain path or the bound it
    is measured against in the same run."""
    x = lambda new, old: f"{new / old:.2f}x"
    s, f, c, p = figures["stereo"], figures["floor"], figures["clear"], figures["pim"]
    lines = [f"physics, one robot: {s['physics']:,.0f} steps/s",
             f"single stereo step (physics, two 100x100 renders, both reduced, RGB split): {s['stereo']:,.0f} steps/s"
             f"; with the previous reduction (Pillow's resize) {s['stereo_pillow']:,.0f} "
             f"({x(s['stereo'], s['stereo_pillow'])}); {s['stereo'] * f['floor'] / 1e6:.2f}x the floor below",
             "robots stepped at once (batched.Robots) beside a Python loop of Worlds [robot-steps/s]; physics: "
             "100 steps", "of random actions from random poses (the share of robot-steps blocked and in contact "
             "beside them):",
             "     B   physics      loop  ratio  us/robot | blocked contact | rendered  loop  ratio | "
             "us a rendered robot-step"]
    for B, b in figures["batch"].items():
        lines.append(f"  {B:4d} {b['physics']:9,.0f} {b['physics_loop']:9,.0f} {x(b['physics'], b['physics_loop']):>6}"
                     f" {1e6 / b['physics']:9.1f} | {b['blocked']:7.0%} {b['contact']:7.0%} |"
                     f" {b['rendered']:8,.0f} {b['rendered_loop']:5,.0f} {x(b['rendered'], b['rendered_loop']):>6} |"
                     f" {1e6 / b['rendered']:.0f}")
    lines += [f"  64 robots far from every wall, turning on the spot (no exact test needed): {c['physics']:,.0f}, "
              f"loop {c['physics_loop']:,.0f} ({x(c['physics'], c['physics_loop'])})",
              f"a stereo step's parts that cannot be skipped [us]: physics {f['physics']:.0f} + cast_rays of 200 rays "
              f"{f['rays']:.0f} + one gather of 20,000 colours {f['gather']:.0f} + the two reductions "
              f"{f['reduce']:.0f} (Pillow's, before: {f['pillow']:.0f}) = the floor {f['floor']:.0f}, at most "
              f"{1e6 / f['floor']:,.0f} steps/s if the rest cost nothing; the whole step {f['step']:.0f} "
              f"({1e6 / f['step']:,.0f} steps/s, {f['floor'] / f['step']:.2f}x the floor)"]
    e = figures.get("env")
    if e is None:
        lines.append("environments: gymnasium is not installed (pip install 'navmem[gym]')")
    else:
        beside = "; ".join(f"{name} {e[k]:,.0f}" if e[k] else f"{name}: not installed" for k, name in (
            ("minigrid", "MiniGrid FourRooms RGB 56x56"), ("miniworld", "Miniworld Hallway 100x100, one camera")))
        lines.append(f"one navmem/Paper-v0 [env-steps/s]: 10x10 images {e['small']:,.0f} (with Pillow's reduction, "
                     f"before: {e['small_pillow']:,.0f}), image_size=100 {e['full']:,.0f} "
                     f"(10x10 at {x(e['small'], e['full'])} the 100x100); {beside}")
    for key, n in (("vector", 16), ("vector64", 64)):
        v = figures.get(key)
        if v is not None:
            lines.append(f"vector env, {n} envs of navmem/Paper-v0: native {v['vector']:,.0f} env-steps/s, "
                         f"SyncVectorEnv over {n} single envs {v['sync']:,.0f} ({x(v['vector'], v['sync'])})")
    one, batch = figures["fast_paths"]["one"], figures["fast_paths"]["batch"]
    lines += [f"fast path, block matching [stereo pairs/s]: a pair a call, every disparity at once "
              f"{one['chosen']:,.0f}, one at a time {one['other']:,.0f} ({x(one['chosen'], one['other'])}); "
              f"512 pairs a call, one disparity at a time {batch['chosen']:,.0f}, every one at once "
              f"{batch['other']:,.0f} ({x(batch['chosen'], batch['other'])})",
              f"image module, classify 512 pairs a call (reduction, both classifiers, block matching): "
              f"{p['region+view']:,.0f} stereo pairs/s; a pair a call {p['per_pair']:,.0f} "
              f"({x(p['region+view'], p['per_pair'])})",
              f"  from the reduced images and strips (both classifiers and block matching, no reduction): "
              f"{p['perception']:,.0f} pairs/s; region classifier alone {p['region']:,.0f}, view classifier "
              f"(block matching) alone {p['view']:,.0f}"]
    return "\n".join(lines)
