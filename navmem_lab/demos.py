"""navmem_lab.demos: the trained robot, and the demo that shows it navigating.

train_robot() trains an image module and every behaviour (navmem_lab.model_files keeps such a
robot in one file: models/paper-robot.npz is bundled, so the demo starts at once). demo() lets
the coordinator take the robot from region to region through its cameras and writes a GIF and a
picture of the route. walk(), route_pilot() and pilot_action() drive a robot along a route by
hand (no learning), for tutorials.

Uses from navmem.py: PIMPerception (4, 8), train_behaviour, BehaviourLearner, Coordinator
(8. Coordinator), the behaviour registry (7), World and its cameras (2, 3); from the lab:
train_pim (training), top_view (plots).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from navmem import (
    CONTACT_CLASSES,
    NO_CONTACT,
    OPPOSITE_SIDE,
    SIDE_HEADING,
    Coordinator,
    Map,
    NavmemError,
    PIMPerception,
    Pose,
    StereoCameras,
    StereoView,
    World,
    behaviour_registry,
    check_range,
    load_map,
    natural_order,
    scenarios,
    train_behaviour,
    wrap_angle,
)
from navmem_lab.model_files import (
    ROBOT_FORMAT,
    ROBOT_VERSION,
    atomic_write,
    bundled_robot,
    load_robot,
    read_model_file,
    refuse_other_kind,
    save_robot,
)
from navmem_lab.plots import behaviour_colour, belief_image, close_figures, top_view
from navmem_lab.progress import progress_bar
from navmem_lab.sweeps import TEST_DECISIONS, scaled_estimate
from navmem_lab.training import PIMDataSettings, train_pim

if TYPE_CHECKING:
    from PIL import Image


def route_pilot(world: World, route: Sequence) -> list:
    """Waypoints (x, y) [m] along a route of region labels: each door, then each centre."""
    m = world.map
    points = []
    for a, b in zip(route, route[1:]):
        points.append(m.door(a, b))
        points.append(m.region(b).centre)
    return points


def pilot_action(pose: Pose, target: tuple) -> str:
    """A hand-written steering rule towards a point: spin when far off, curve when near, else forward.

    This is not learned: it uses the true pose, and it is here to show the
    world (navmem's learned behaviours come with the learning core).
    """
    error = wrap_angle(math.atan2(target[1] - pose.y, target[0] - pose.x) - pose.theta)
    if abs(error) > math.radians(25):
        return "spin_left" if error > 0 else "spin_right"
    if abs(error) > math.radians(6):
        return "curve_left" if error > 0 else "curve_right"
    return "forward"


def walk(world: World, route: Sequence, max_steps: int = 2000, reach: float = 0.2):
    """Drive the robot with pilot_action along a route of region labels; yield every Step.

    Stops after max_steps steps in all, or when the last waypoint is within reach [m].
    """
    steps = 0
    for target in route_pilot(world, route):
        while math.hypot(target[0] - world.pose.x, target[1] - world.pose.y) >= reach:
            if steps == max_steps:
                return
            yield world.step(pilot_action(world.pose, target))
            steps += 1


TRAIN_ROBOT_SECONDS = (5.9, 0.70e-3, 4.4)
"""What `navmem demo --train` took on the project's 2-core machine, idle, at PROBE_SECONDS_PER_DECISION
(its defaults: 20 s): (seconds for the image module of 60 views a region, seconds a decision of a
behaviour learning through the true view, its keep_best tests included, seconds for the task and its
pictures)."""


def train_robot_time(iterations: int = 1000, keep_best: int = 0, behaviours: int = 15,
                     per_decision: float | None = None) -> tuple:
    """(seconds, a line saying so) that demo --train will take here: TRAIN_ROBOT_SECONDS for ``behaviours``
    behaviours of ``iterations`` decisions each and their keep_best tests (TEST_DECISIONS each), scaled
    by a decision's time measured now (``per_decision``, default probe_rate()) against
    PROBE_SECONDS_PER_DECISION."""
    pim, per, task = TRAIN_ROBOT_SECONDS
    decisions = behaviours * (iterations + keep_best * (iterations // 1000) * TEST_DECISIONS)
    return scaled_estimate(pim + per * decisions + task, f"{behaviours} behaviours of {iterations:,} decisions"
                           + (f" and {keep_best} validation tests every 1,000" if keep_best else ""), per_decision)


def train_robot(map="paper", iterations: int = 1000, seed: int = 0, per_region: int = 60, keep_best: int = 0,
                progress=None) -> tuple:
    """A trained robot, quickly: an image module and every behaviour that applies on the map.

    The Processing Image Module learns from ``per_region`` views a region; each behaviour
    learns for ``iterations`` decisions with the true region and the class of view of the
    true depth (PIMPerception's ground-truth switch: nothing is rendered, so it is fast), as
    `navmem reproduce` does; it can then run through the cameras, whose classes of view are
    the same. The defaults are small budgets, for a quick look: they learn most behaviours, not
    all of them reliably (reproduce's 10,000 decisions a behaviour make them reliable; see
    docs/guide/learning.rst for what they give). keep_best: see train_behaviour (the bundled robot
    was made with 20). Returns (pim, {name: BehaviourLearner}).
    """
    check_range("train_robot", "iterations", iterations, 1, None, integer=True)
    m = map if isinstance(map, Map) else load_map(map)
    say = progress or (lambda message: None)
    with progress_bar(progress, 0, "image module: training views", "view") as bar:
        pim = train_pim(m, seed=seed, data=PIMDataSettings(per_region=per_region, val_per_region=5,
                                                           test_per_region=5), count=bar.count)
    say(f"image module: learned from {per_region} views a region")
    learn_with = PIMPerception(pim, region="truth", view="truth")
    used = [b for b in behaviour_registry() if scenarios(m, b)]
    learners = {}
    with progress_bar(progress, len(used), "behaviour", "behaviour") as bar:
        for b in used:
            learners[b.name] = train_behaviour(m, b, iterations, learn_with, seed=seed, keep_best=keep_best)
            bar.step(f"{b.name} learned ({iterations} decisions)")
    return pim, learners


HOLD_LAST_FRAME = 3000
"""How long the demo's GIF shows its last frame [ms] (every other frame: 80 ms), before it loops."""


class _DemoStop(Exception):
    """Raised by the demo's watcher to end a task that has run out of steps."""


def _font(size: int):
    """A scalable font for the frames: matplotlib's DejaVu Sans (matplotlib is always there, and its
    text keeps its spaces), else Pillow's own scalable one, else the bitmap one."""
    from PIL import ImageFont
    try:
        import matplotlib
        return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts/ttf/DejaVuSans.ttf"), size)
    except (OSError, ImportError):                      # no FreeType
        try:
            return ImageFont.load_default(size=size)
        except (TypeError, OSError, ImportError):      # Pillow < 10.1
            return ImageFont.load_default()


def _gif_palette(m: Map, cameras: StereoCameras, colours) -> Image.Image:
    """One palette for every frame of a GIF of map m: from its top view, a view out of every opening of
    every region, and ``colours`` exactly (the behaviours' and the text's: a frame shows them as the PNG
    does). Shared, it makes quantizing quick and frames small."""
    from PIL import Image
    views = [cameras.render((*reg.centre, SIDE_HEADING[side])).left for reg in m.regions for side in reg.openings]
    h = views[0].shape[0]
    top = np.asarray(Image.fromarray(top_view(m, scale=2)).resize((h * m.cols, h * m.rows)))[:h]
    exact = list(dict.fromkeys(tuple(int(v) for v in c) for c in colours))
    rest = Image.fromarray(np.concatenate(views + [top], axis=1)).quantize(colors=256 - len(exact),
                                                                           method=Image.Quantize.MEDIANCUT)
    entries = [tuple(c) for c in exact] + [tuple(rest.getpalette()[3 * k:3 * k + 3]) for k in range(256 - len(exact))]
    palette = Image.new("P", (1, 1))
    palette.putpalette([v for c in entries for v in c])
    return palette


def _legend_strip(width: int, colour: dict, font, start: str, target: str) -> Image.Image:
    """The demo's legend, under every frame: the outlines of the start and target regions, and the
    colour of the trajectory under each behaviour (the trajectory takes the colour of the behaviour
    that drove it)."""
    from PIL import Image, ImageDraw
    line = font.size + 5 if hasattr(font, "size") else 14
    cols = 3
    rows = -(-len(colour) // cols)
    strip = Image.new("RGB", (width, (rows + 1) * line + 12), (250, 250, 250))
    draw = ImageDraw.Draw(strip)
    x = 8
    for text, ink in ((f"start region {start}", (30, 30, 200)), (f"target region {target}", (0, 160, 0))):
        draw.rectangle([x, 7, x + 16, 7 + line - 6], outline=ink, width=2)
        draw.text((x + 22, 5), text, fill=(20, 20, 20), font=font)
        x += 30 + int(draw.textlength(text, font=font))
    draw.text((x + 6, 5), "trajectory: the colour of the behaviour that drove it", fill=(20, 20, 20), font=font)
    cell = (width - 16) // cols
    for k, (name, ink) in enumerate(colour.items()):
        cx, cy = 8 + (k // rows) * cell, 6 + (k % rows + 1) * line
        draw.rectangle([cx, cy + 3, cx + 16, cy + line - 5], fill=ink)
        draw.text((cx + 22, cy), name.replace("_", " "), fill=(20, 20, 20), font=font)
    return strip


def _task_frame(top: np.ndarray, view: StereoView, lines, font, scale: float = 1.6, legend=None) -> Image.Image:
    """One frame of the demo: the top view, both cameras (enlarged ``scale`` times), the status
    lines under the cameras, and under all that the ``legend`` image if one is given.
    lines: [(text, (r, g, b)), ...], the first one the title.
    """
    from PIL import Image, ImageDraw
    top = Image.fromarray(top)
    size = int(scale * view.left.shape[1])
    pad, line = 10, font.size + 5 if hasattr(font, "size") else 16
    width = top.width + 3 * pad + 2 * size
    height = max(top.height, size + 2 * pad + line * len(lines))
    frame = Image.new("RGB", (width, height + (legend.height if legend is not None else 0)), (250, 250, 250))
    if legend is not None:
        frame.paste(legend, (0, height))
    frame.paste(top, (0, 0))
    draw = ImageDraw.Draw(frame)
    for k, (name, img) in enumerate((("left camera", view.left), ("right camera", view.right))):
        x = top.width + pad + k * (size + pad)
        frame.paste(Image.fromarray(img).resize((size, size), Image.NEAREST), (x, 0))
        box = draw.textbbox((x + 4, 3), name, font=font)
        draw.rectangle([box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2], fill=(255, 255, 255))
        draw.text((x + 4, 3), name, fill=(30, 30, 30), font=font)
    y = size + pad
    for text, colour in lines:
        draw.text((top.width + pad, y), text, fill=colour, font=font)
        y += line
    return frame


def _demo_summary(m: Map, run: dict, info: dict, colour: dict):
    """The demo's summary figure: the whole trajectory, the reward of every activation, the regions."""
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(12, 5.6), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[1, 1.25])
    ax = fig.add_subplot(grid[:, 0])
    segs = [(pts, colour[name]) for name, pts, _ in run["segments"]]
    ax.imshow(top_view(m, None, camera=None, scale=8, labels=False, segments=segs,
                       outline={info["start"]: (30, 30, 200), info["target"]: (0, 160, 0)}),
              extent=(0, m.width, 0, m.height))
    for reg in m.regions:
        ax.text(*reg.centre, reg.label, ha="center", va="center", fontsize=8, color="0.25")
    if segs and segs[0][0]:
        x, y, _ = segs[0][0][0]
        ax.plot([x], [y], "o", color="tab:blue", ms=7, label="start")
        x, y, _ = segs[-1][0][-1]
        ax.plot([x], [y], "*", color="tab:green" if info["reached"] else "tab:red", ms=12, label="end")
    used = list(dict.fromkeys(name for name, _, _ in run["segments"]))
    for name in used:
        ax.plot([], [], color=np.array(colour[name]) / 255, lw=3, label=name.replace("_", " "))
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.11), ncol=2, frameon=False)
    verdict = "reached" if info["reached"] else ("stopped before" if info["stopped"] else "did not reach")
    ax.set_title(f"map {m.name!r}: region {info['start']} to {info['target']}: {verdict} the target\n"
                 f"{info['steps']} steps ({0.1 * info['steps']:.0f} s of driving), "
                 f"{len(info['activations'])} activations, {info['contacts']} decisions touching a wall",
                 fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    bars = fig.add_subplot(grid[0, 1])
    acts = info["activations"]
    n = np.arange(1, len(acts) + 1)
    bars.bar(n, [a[2] for a in acts], color=[np.array(colour[a[0]]) / 255 for a in acts])
    marks = {"right_region": "ok", "released": "ok", "wrong_region": "wrong", "timeout": "time"}
    for k, (_, region, total, outcome) in zip(n, acts):
        mark = marks.get(outcome, outcome)
        bars.annotate(f"{region}\n{mark}", (k, total), ha="center", va="bottom" if total >= 0 else "top",
                      fontsize=7, xytext=(0, 2 if total >= 0 else -2), textcoords="offset points")
    bars.axhline(0, color="0.3", lw=0.8)
    bars.set_xlabel("activation (region it ran in, and how it ended)")
    bars.set_ylabel("reward of the activation")
    bars.set_xticks(n)
    bars.margins(y=0.25)
    bars.set_title("the coordinator's activations, coloured by behaviour", fontsize=9)
    line = fig.add_subplot(grid[1, 1])
    labels = list(dict.fromkeys([r for r in info["regions"]] + [lab for _, lab in run["estimated"]]))
    index = {lab: k for k, lab in enumerate(labels)}
    steps = [s for s, lab in run["true"] if lab is not None]
    line.step(steps, [index[lab] for _, lab in run["true"] if lab is not None], where="post", color="0.2",
              label="true region")
    right = [(s, index[e]) for (s, e), (_, t) in zip(run["estimated"], run["true"]) if e == t]
    wrong = [(s, index[e]) for (s, e), (_, t) in zip(run["estimated"], run["true"]) if e != t]
    for pts, c, lab in ((right, "tab:green", "most likely region right"),
                        (wrong, "tab:red", "most likely region wrong")):
        if pts:
            line.plot(*zip(*pts), ".", color=c, ms=4, label=lab)
    line.set_yticks(range(len(labels)), labels, fontsize=7)
    line.set_xlabel("physics step (0.1 s)")
    line.set_ylabel("region")
    line.legend(fontsize=7, loc="best")
    line.set_title(f"where am I: the belief's most likely region (the coordinator acts on it)\n"
                   f"is the true one in {100 * info['region_right']:.0f}% of the frames", fontsize=9)
    fig.suptitle(f"navmem demo: a robot {info['robot']} (image module from {info['per_region']} views a region, "
                 f"{info['iterations']} decisions of learning a behaviour)", fontsize=10)
    return fig


def demo(out_dir, map_name: str = "paper", seed: int = 0, iterations: int = 1000, start=None, target=None,
         max_steps: int = 3000, every: int = 8, per_region: int = 60, train: bool = False, robot=None,
         save_to=None, keep_best: int = 0, known: bool = False, progress=None) -> dict:
    """A trained robot on a whole navigation task: an animated GIF and a summary PNG in ``out_dir``.

    The robot is the one navmem ships for the map (bundled_robot; or the file ``robot``), whose
    behaviours learned 10,000 decisions each: load_robot reads its whole image module (a version-1
    file's is trained again). A ``robot`` file that is missing, of another kind or stale is an error (never
    silently another robot). When no robot is bundled, when the bundled one no longer fits the
    code (the progress says why) or with train=True, train_robot learns one quickly, after the estimate
    of its time (train_robot_time) (``per_region`` views a region for the image module, ``iterations``
    decisions a behaviour, ``seed``, ``keep_best``); ``save_to`` keeps it (save_robot), and is refused before any work
    if it names a file that is not a trained robot.
    Then the Coordinator takes it from ``start`` to ``target`` (by default the ends
    of the map's longest shortest route), seeing through its cameras: the class of region from
    the Region Classifier and the class of view from the View Classifier, as in the paper; it is
    not told where it starts (known=False, the default: its belief starts uniform) and works it
    out from memory. A frame every ``every`` physics steps shows the top view shaded by the belief
    (belief_image) with the trajectory (coloured by behaviour), both cameras, the true region and
    the most likely place, the class of region seen, class of view, class of contact, turned
    angle, the active behaviour, its action and last reward. The task stops after ``max_steps``
    physics steps. ``progress(message)`` reports.
    Returns the paths, the task's numbers and its activations.
    """
    from PIL import Image
    check_range("demo", "max_steps", max_steps, 1, None, integer=True)
    check_range("demo", "every", every, 1, None, integer=True)
    check_range("demo", "seed", seed, 0, None, integer=True)
    check_range("demo", "iterations", iterations, 1, None, integer=True)
    check_range("demo", "keep_best", keep_best, 0, 100_000, integer=True)
    check_range("demo", "per_region", per_region, 1, 100_000, integer=True)
    if Path(out_dir).exists() and not Path(out_dir).is_dir():
        raise NavmemError(f"demo: {out_dir} is a file; give a folder to write the demo's pictures into")
    say = progress if callable(progress) else (lambda message: None)
    m = load_map(map_name) if not isinstance(map_name, Map) else map_name
    if start is None:                # one end of the longest of the shortest routes: the most to see
        longest = {a.label: max(m.hops(a.label).values()) for a in m.regions}
        start = min((lab for lab in longest if longest[lab] == max(longest.values())), key=natural_order)
    if target is None:
        hops = m.hops(m.region(start).label)
        target = min((lab for lab in hops if hops[lab] == max(hops.values())), key=natural_order)
    start, target = m.region(start), m.region(target)
    if start is target:
        raise NavmemError(f"demo: the start and the target are both region {start.label}; the task needs two "
                          + (f"regions, and map {m.name!r} has one" if len(m.regions) == 1 else "different regions"))
    if train and robot is not None:
        raise NavmemError("demo: give a robot file or train=True (--train), not both")
    if save_to is not None:
        refuse_other_kind(save_to, ROBOT_FORMAT)          # say so now, not after the training
    out = Path(out_dir)
    t0 = time.perf_counter()
    pim = learners = None
    path = None if train else (Path(robot) if robot is not None else bundled_robot(m.name))
    if robot is not None:                         # missing, or not a robot: say so before anything else
        read_model_file(path, ROBOT_FORMAT, ROBOT_VERSION, "trained robot",
                         "give a file from `navmem demo --save-robot`, or leave out --robot", lambda a: None)
    if path is not None:
        say(f"loading the robot {path.name}")
        try:
            pim, learners = load_robot(path, m, progress=None)
            source = f"loaded from {path.name}"
            say(f"robot {source} ({time.perf_counter() - t0:.1f} s)")
        except NavmemError as err:
            lasting = ("make one with `navmem demo --train --iterations 10000 --keep-best 20 --save-robot "
                       f"{path.name}`")
            if robot is not None:                 # the file the user named: never swap in another robot
                raise NavmemError(f"{err} ({lasting}, or leave out --robot)") from None
            say(f"the bundled robot does not fit: {err}: training a robot quickly instead ({lasting})")
    if learners is None:
        if progress:                                # the estimate's probe costs a fifth of a second
            say(train_robot_time(iterations, keep_best, sum(1 for b in behaviour_registry() if scenarios(m, b)))[1])
        pim, learners = train_robot(m, iterations, seed, per_region, keep_best, say)
        source = f"trained in {time.perf_counter() - t0:.0f} s"
    if save_to is not None:
        say(f"wrote {save_robot(save_to, pim, learners)}")
    trained = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    coordinator = Coordinator(m, learners, PIMPerception(pim, region="pim", view="cameras"), seed=seed)
    exit = coordinator.route_exit(start, target)
    entry = OPPOSITE_SIDE[exit] if exit and OPPOSITE_SIDE[exit] in start.openings else \
        next((side for side in start.openings if side != exit), exit)      # a dead end: in by its way out
    names = sorted(learners)
    colour = {n: behaviour_colour(n) for n in names}           # the same in the GIF, the PNG and the plots
    font, world = _font(13), coordinator.world
    ink = [(0, 0, 0), (60, 60, 60), (20, 20, 20), (0, 130, 0), (200, 0, 0), (250, 250, 250), (255, 255, 255),
           (30, 30, 200), (0, 160, 0), (220, 40, 40), (240, 170, 0)] + list(colour.values())
    palette = _gif_palette(m, world.cameras, ink)
    legend = _legend_strip(_task_frame(top_view(m, scale=8), world.see(), [], font).width, colour, _font(11),
                           start.label, target.label)
    run = {"steps": 0, "segments": [], "activations": [], "frames": [], "pim_right": 0, "contacts": 0,
           "regions": [start.label], "estimated": [], "true": []}
    arcs = learners[names[0]].settings.arcs

    def watch(world, moment):
        new = not run["segments"] or run["segments"][-1][2] is not None
        if new:
            run["segments"].append((moment.behaviour, [world.pose], None))
        if not moment.ended:
            run["steps"] += 1
            run["segments"][-1][1].append(world.pose)
            reg = world.region
            if reg is not None and reg.label != run["regions"][-1]:
                run["regions"].append(reg.label)
                say(f"navigation: region {reg.label} after {run['steps']} steps")
        elif moment.class_of_contact != NO_CONTACT:
            run["contacts"] += 1
        if moment.outcome is not None:
            name, points, _ = run["segments"][-1]
            run["segments"][-1] = (name, points, moment.outcome)
            run["activations"].append((name, moment.region, moment.total, moment.outcome))
        if (not moment.ended and run["steps"] % every == 1) or moment.outcome is not None:
            run["frames"].append(frame(world, moment))
        if run["steps"] >= max_steps and not moment.ended:
            raise _DemoStop

    def frame(world, moment):
        view = world.see()
        read, view_class = pim.classify_view(view)
        believed, side, p = coordinator.belief.most_likely()
        true = world.region
        run["pim_right"] += true is not None and believed is true
        run["estimated"].append((run["steps"], believed.label))
        run["true"].append((run["steps"], true.label if true else None))
        b = learners[moment.behaviour].behaviour
        seen = (f"class of view {moment.class_of_view}" if b.at_sight else
                f"class of view {view_class} (not used: a blind behaviour)")
        ok = true is not None and believed is true
        reward = "-" if moment.reward is None else f"{moment.reward:+.2f}"
        lines = [(f"map {m.name!r}: region {start.label} to target {target.label}", (0, 0, 0)),
                 (f"step {run['steps']}  ({0.1 * run['steps']:.1f} s of driving)", (60, 60, 60)),
                 (f"true region {true.label if true else '-'} ({true.kind.replace('_', '-') if true else '-'})",
                  (20, 20, 20)),
                 (f"believed: region {believed.label}, entered by {side} ({100 * p:.0f}%)",
                  (0, 130, 0) if ok else (200, 0, 0)),
                 (f"class of region seen now: {read}", (20, 20, 20)),
                 (seen, (20, 20, 20)),
                 (f"class of contact {moment.class_of_contact} ({CONTACT_CLASSES[moment.class_of_contact]})",
                  (200, 0, 0) if moment.class_of_contact != NO_CONTACT else (20, 20, 20)),
                 (f"turned angle {math.degrees(moment.turned_angle):+.0f} deg "
                  f"(class {moment.class_of_turned_angle} of {arcs})"
                  + ("" if "class_of_turned_angle" in b.inputs else " (not used)"), (20, 20, 20)),
                 (f"behaviour {moment.behaviour}" + (f": {moment.outcome.replace('_', ' ')}" if moment.outcome
                                                      else ""), colour[moment.behaviour]),
                 (f"action {moment.action}, last reward {reward}, total {moment.total:+.1f}", (20, 20, 20))]
        segs = [(pts, colour[name]) for name, pts, _ in run["segments"]]
        top = belief_image(m, coordinator.belief.p, world.pose, scale=8, camera=world.cameras.settings,
                           radius=world.robot.radius, segments=segs,
                           outline={start.label: (30, 30, 200), target.label: (0, 160, 0)})
        return _task_frame(top, view, lines, font, legend=legend).quantize(palette=palette, dither=Image.Dither.NONE)

    try:
        task = coordinator.navigate(start.label, target.label, known=known, rng=np.random.default_rng(seed),
                                    entry=entry, watch=watch)
        reached, stopped = task.success, False
    except _DemoStop:
        reached, stopped = world.region is target, True
    navigated = time.perf_counter() - t0 - trained
    say(f"navigation: {'reached' if reached else 'did not reach'} region {target.label} in {run['steps']} steps; "
        f"writing {len(run['frames'])} frames")
    gif, png = out / "demo.gif", out / "demo.png"
    frames = run["frames"]
    durations = [80] * (len(frames) - 1) + [HOLD_LAST_FRAME]           # the end stays up to be read
    atomic_write(gif, lambda f: frames[0].save(f, format="GIF", save_all=True, append_images=frames[1:],
                                                 duration=durations, loop=0))
    info = {"gif": gif, "png": png, "steps": run["steps"], "regions": run["regions"], "contacts": run["contacts"],
            "frames": len(frames), "reached": reached, "stopped": stopped, "start": start.label,
            "target": target.label, "activations": run["activations"],
            "region_right": run["pim_right"] / max(1, len(frames)), "train_seconds": trained, "robot": source,
            "iterations": min(lr.iterations for lr in learners.values()), "per_region": pim.data.per_region,
            "navigate_seconds": navigated}
    atomic_write(png, lambda f: _demo_summary(m, run, info, colour).savefig(f, format="png", dpi=100))
    close_figures()
    info["seconds"] = time.perf_counter() - t0
    return info
