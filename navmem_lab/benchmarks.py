"""navmem_lab.benchmarks: speed figures, and the soak test.

bench() measures physics steps and rendered stereo steps a second; bench_batch() robot-steps a
second against the number of robots stepped at once (navmem_lab.batched.Robots beside a loop of Worlds);
bench_batch_clear() the same far from every wall; bench_floor() what the parts of a stereo step
that cannot be skipped cost; bench_reduction() the numpy reduction beside Pillow's;
bench_vector_env() the native vector env beside Gymnasium's SyncVectorEnv; bench_pim() the image
module's training time and stereo pairs a second (beside the 1-NN baseline, and beside the
reduction by Pillow); bench_sweep() the speed-up of a sweep on more worker processes. soak()
drives a robot for a million steps and checks, as it goes, that nothing breaks (soak_problem: no
NaN, never inside a wall, images sound, no memory leak).

Uses from navmem.py: World and its physics (2. World and robot), the stereo cameras (3),
train_pim and the PIM's perception (4).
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
    NavmemError,
    PIMDataSettings,
    World,
    check_range,
    grey_levels,
    reduce_image,
    split_rgb,
    train_pim,
)
from navmem_lab.batched import Robots, render_many
from navmem_lab.experiments import nearest_neighbour_regions
from navmem_lab.progress import progress_bar
from navmem_lab.sweeps import SweepSpec, local_executor, sweep


def bench_pim(map="paper", seed: int = 0, per_region: int | None = None, pairs: int = 1000,
              progress=None) -> dict:
    """Time to train a module, and classification rates [stereo pairs/s], measured in one run.

    Rates are for already rendered 100x100 pairs (rendering is the cameras' cost, not the
    module's), best of three runs each: 'region+view' is the whole classify of a batch of
    ``pairs`` (reduction, both classifiers, block matching); 'per_pair' the same, a pair a call
    (the obvious loop; the tests check that both give the same classes); 'region+view_pillow' the
    batch with its images reduced by Pillow one at a time, as classify did before; 'perception'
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
        images = pim._prepare(left, right)[0]
        nearest_neighbour_regions(*pim.baseline, images)

    def classify_pillow():                    # the images reduced by Pillow one at a time instead
        size = pim.cameras.settings.reduced
        images = np.stack([[_pillow_reduce(a, size), _pillow_reduce(b, size)] for a, b in zip(left, right)])
        a, b = pim.view.settings.rows
        strips = np.stack([grey_levels(left[:, a:b]), grey_levels(right[:, a:b])], axis=1)
        return pim.region.predict(images), pim.view.predict(pim.profiles(strips))

    images, strips = pim._prepare(left, right)
    return {"data_seconds": pim.timings["data"], "fit_seconds": pim.timings["fit"],
            "region+view": rate(lambda: pim.classify(left, right)),
            "per_pair": rate(lambda: [pim.classify(left[k], right[k]) for k in range(few)], few),
            "region+view_pillow": rate(classify_pillow),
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


def _pillow_reduce(image, size: int) -> np.ndarray:
    """The reduction as navmem made it before numpy did: Pillow's bilinear resize of one image."""
    from PIL import Image
    return np.asarray(Image.fromarray(image).resize((size, size), Image.BILINEAR))


def _stereo_step(world: World, action: int) -> None:
    """One stereo step: the physics, both cameras rendered, the pair reduced in one call, RGB split."""
    world.step(action)
    cams = world.cameras
    view = cams.render(world.pose)
    small = cams.reduce(np.stack([view.left, view.right]))
    split_rgb(small[0])
    split_rgb(small[1])


def bench(map_name: str = "paper", repeats: int = 5, physics_steps: int = 20000,
          stereo_steps: int = 1500, seed: int = 0) -> dict:
    """Steps per second of the physics alone and of a full stereo step (median of repeats).

    A stereo step is a physics step, both cameras rendered at 100x100, the pair reduced to
    10x10 by the cameras' own reduction in one call and split into RGB planes ('stereo'); the
    same with each image reduced by Pillow on its own, as navmem did before ('stereo_pillow'),
    in the same run, the two taking turns.
    """
    check_range("bench", "repeats", repeats, 1, 100, integer=True)
    check_range("bench", "physics_steps", physics_steps, 1, None, integer=True)
    check_range("bench", "stereo_steps", stereo_steps, 1, physics_steps, integer=True)
    world = World(map_name, seed=seed)
    cams = world.cameras
    size = cams.settings.reduced
    actions = [int(a) for a in np.random.default_rng(seed).integers(len(ACTIONS), size=physics_steps)]
    physics, stereo, pillow = [], [], []
    for _ in range(repeats):
        t = time.perf_counter()
        for a in actions:
            world.step(a)
        physics.append(physics_steps / (time.perf_counter() - t))
        t = time.perf_counter()
        for a in actions[:stereo_steps]:
            _stereo_step(world, a)
        stereo.append(stereo_steps / (time.perf_counter() - t))
        t = time.perf_counter()
        for a in actions[:stereo_steps]:
            world.step(a)
            view = cams.render(world.pose)
            split_rgb(_pillow_reduce(view.left, size))
            split_rgb(_pillow_reduce(view.right, size))
        pillow.append(stereo_steps / (time.perf_counter() - t))
    return {"physics": statistics.median(physics), "stereo": statistics.median(stereo),
            "stereo_pillow": statistics.median(pillow)}


def bench_floor(map_name: str = "paper", steps: int = 500, repeats: int = 5, seed: int = 0) -> dict:
    """What the parts of a stereo step that no renderer of these images can skip cost, in
    microseconds a step (best of ``repeats`` over ``steps`` poses of random driving), beside the
    whole step: 'physics' (World.step), 'rays' (cast_rays of the pair's 2 x 100 rays), 'gather'
    (one np.take of a precomputed colour index per pixel, the 20,000 of a pair: the issue's
    floor of the composition), 'pillow' (Pillow's bilinear resize of both images, the reference
    the reduction must equal) and 'step' (bench's stereo step). 'floor' is the sum of the four:
    no stereo step built from these parts is quicker, even if everything else cost nothing.
    """
    from navmem import cast_rays
    check_range("bench_floor", "steps", steps, 1, None, integer=True)
    check_range("bench_floor", "repeats", repeats, 1, 100, integer=True)
    world = World(map_name, seed=seed)
    cams, m = world.cameras, world.map
    size = cams.settings.reduced
    actions = [int(a) for a in np.random.default_rng(seed).integers(len(ACTIONS), size=steps)]
    poses = []
    for a in actions:
        world.step(a)
        poses.append(world.pose)
    views = [cams.render(p) for p in poses[:8]]
    index = np.random.default_rng(seed).integers(0, len(cams._table), size=(2, *views[0].left.shape[:2]))

    def physics():
        for a in actions:
            world.step(a)

    def rays():
        for p in poses:
            cast_rays(m.grid, m.settings.cell_size, *cams.rays(p))

    def gather():
        for _ in poses:
            np.take(cams._table, index)

    def pillow():
        for k in range(len(poses)):
            v = views[k % len(views)]
            _pillow_reduce(v.left, size)
            _pillow_reduce(v.right, size)

    def step():
        for a in actions:
            _stereo_step(world, a)

    best = dict.fromkeys(("physics", "rays", "gather", "pillow", "step"), math.inf)
    for _ in range(repeats):
        for key, f in (("physics", physics), ("rays", rays), ("gather", gather), ("pillow", pillow), ("step", step)):
            t = time.perf_counter()
            f()
            best[key] = min(best[key], (time.perf_counter() - t) / steps * 1e6)
    best["floor"] = best["physics"] + best["rays"] + best["gather"] + best["pillow"]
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
        if robots._near(np.array([p[0]]), np.array([p[1]]))[0] == 0:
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


def bench_reduction(pairs: int = 64, repeats: int = 5, seed: int = 0) -> dict:
    """Microseconds per 100x100 image reduced to 10x10: numpy one stereo pair a call ('pair'), numpy
    ``pairs`` pairs a call ('batch'), Pillow one image a call ('pillow'); best of ``repeats``."""
    check_range("bench_reduction", "pairs", pairs, 1, 10_000, integer=True)
    world = World("paper", seed=seed)
    cams = world.cameras
    views = [cams.render(world.random_pose()) for _ in range(pairs)]
    batch = np.stack([np.stack([v.left, v.right]) for v in views])
    best = dict.fromkeys(("pair", "batch", "pillow"), math.inf)
    for _ in range(repeats):
        for key, f in (("pair", lambda: [reduce_image(b) for b in batch]), ("batch", lambda: reduce_image(batch)),
                       ("pillow", lambda: [_pillow_reduce(im, 10) for b in batch for im in b])):
            t = time.perf_counter()
            f()
            best[key] = min(best[key], (time.perf_counter() - t) / (2 * pairs) * 1e6)
    return best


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
