"""navmem_lab.plots: the figures, each a function that returns a matplotlib Figure.

Activations (the paper's Figures 4-8), Q-tables as heatmaps, Dyna update traces, the Region
Classifier's codebooks and confusion, the classes of view, sweeps, aliasing, the robot's view
(the map from above beside both cameras), and the belief over places shaded on the map.
matplotlib is imported inside each function, on first use, and never chooses a backend;
``path=`` writes the figure too.

top_view draws the map from above (Pillow, no matplotlib): the notebook pictures of a Map and a
World, the demo's and the manual drive's frames.

Uses from navmem.py: Map and PALETTES (1. Map), World and RobotSettings (2), StereoView and
CameraSettings (3), the Processing Image Module (4), Update (5. Learning core), places (6.
Memory), the learners and their Activations (8. Coordinator).
"""

from __future__ import annotations

import io
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navmem import (
    ACTION_NAMES,
    ACTIONS,
    BEHAVIOUR_INPUTS,
    CONTACT_CLASSES,
    NO_CONTACT,
    PALETTES,
    PLANE_NAMES,
    REGION_KINDS,
    REWARD_SET_NAMES,
    Activation,
    BehaviourLearner,
    CameraSettings,
    Map,
    NavmemError,
    ProcessingImageModule,
    RobotSettings,
    StereoView,
    Update,
    World,
    check_choice,
    check_range,
    places,
)
from navmem_lab.diagnostics import dyna_steps, view_class_map
from navmem_lab.model_files import LEARNER_FORMAT, LEARNER_VERSION, atomic_write, read_model_file
from navmem_lab.sweeps import SWEEP_METRICS, SweepResult, sweep_table

# -- One colour per behaviour ---------------------------------------------------------

BEHAVIOUR_COLOURS = {
    "cross_corridor": (31, 119, 180), "curve_go_away": (255, 127, 14), "curve_turn_left": (44, 160, 44),
    "curve_turn_right": (214, 39, 40), "four_way_go_away": (148, 103, 189), "four_way_left": (140, 86, 75),
    "four_way_right": (247, 129, 191), "four_way_straight": (127, 127, 127), "three_way_go_away": (188, 189, 34),
    "three_way_stem_left": (23, 190, 207), "three_way_stem_right": (40, 40, 130),
    "three_way_wall_left_right": (255, 215, 0), "three_way_wall_left_straight": (0, 0, 0),
    "three_way_wall_right_left": (0, 230, 140), "three_way_wall_right_straight": (128, 0, 0),
    "turn_back": (200, 0, 200),
}
"""The colour [RGB, 0-255] of each of navmem's sixteen behaviours, by name, in every picture (the
demo's GIF and PNG, the plots): no two closer than 67 apart in RGB, so that none is mistaken for another."""


def behaviour_colour(name: str) -> tuple:
    """A behaviour's colour [RGB, 0-255]: BEHAVIOUR_COLOURS', or for a plugin's behaviour one drawn from
    its name (the same in every run and picture)."""
    if name in BEHAVIOUR_COLOURS:
        return BEHAVIOUR_COLOURS[name]
    seed = sum((k + 1) * ord(c) for k, c in enumerate(name))
    return tuple(int(v) for v in np.random.default_rng(seed).integers(30, 226, size=3))

# -- The map from above (Pillow, imported inside) -----------------------------


def top_view(map: Map, pose=None, trajectory=None, camera: CameraSettings | None = None,
             scale: int = 6, labels: bool = True, radius: float | None = None, segments=None,
             outline=None) -> np.ndarray:
    """The map from above as an RGB image: walls in their palettes, region labels,
    the robot (disk, heading, field of view) and an optional trajectory.

    scale is the number of pixels per grid cell; radius the robot's [m]
    (by default RobotSettings().radius). ``segments``: pieces of trajectory in
    their own colours, [(points, (r, g, b)), ...]; ``outline``: {region label:
    (r, g, b)}, tiles to frame (a start, a target).
    """
    check_range("top_view", "scale", scale, 1, 64, integer=True)
    from PIL import Image, ImageDraw
    bases = np.array([PALETTES[p][0] for p in map.palettes], np.uint8)
    g = np.pad(map.grid, 1, constant_values=1)
    face = (map.grid == 1) & ((g[:-2, 1:-1] == 0) | (g[2:, 1:-1] == 0) | (g[1:-1, :-2] == 0) | (g[1:-1, 2:] == 0))
    floor = (0.2 * bases[map.palette_index] + 0.8 * 238).astype(np.uint8)        # floors lightly tinted
    img = np.where(face[..., None], bases[map.palette_index], floor)             # walls in their palette
    img[(map.grid == 1) & ~face] = (70, 70, 74)                                 # rock behind the walls
    img = img[::-1]                                                              # north up
    im = Image.fromarray(np.ascontiguousarray(img)).resize(
        (img.shape[1] * scale, img.shape[0] * scale), Image.NEAREST)
    draw = ImageDraw.Draw(im)
    c = map.settings.cell_size
    hpx = im.size[1]

    def px(x, y):
        return (x / c * scale, hpx - y / c * scale)

    if labels:
        for reg in map.regions:
            cx, cy = px(*reg.centre)
            draw.text((cx, cy), reg.label, fill=(60, 60, 60), anchor="mm")
    ts = map.settings.tile_size
    for label, colour in (outline or {}).items():
        x0, y0 = map.region(label).centre[0] - ts / 2, map.region(label).centre[1] - ts / 2
        draw.rectangle([px(x0, y0 + ts), px(x0 + ts, y0)], outline=tuple(colour), width=max(2, scale // 3))
    if trajectory is not None and len(trajectory) > 1:
        draw.line([px(p[0], p[1]) for p in trajectory], fill=(30, 120, 220), width=2)
    for points, colour in segments or ():
        if len(points) > 1:
            draw.line([px(p[0], p[1]) for p in points], fill=tuple(colour), width=max(2, scale // 3))
    if pose is not None:
        x, y, th = pose
        cam = camera or CameraSettings()
        reach = 1.2
        for a in (th + cam.fov / 2, th - cam.fov / 2):
            draw.line([px(x, y), px(x + reach * math.cos(a), y + reach * math.sin(a))],
                      fill=(240, 170, 0), width=1)
        r = (radius or RobotSettings().radius) / c * scale
        cx, cy = px(x, y)
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], fill=(220, 40, 40), outline=(80, 0, 0))
        draw.line([(cx, cy), px(x + 0.2 * math.cos(th), y + 0.2 * math.sin(th))], fill=(255, 255, 255), width=2)
    return np.asarray(im)


# -- Pictures (matplotlib is imported inside, on first use) --------------------


def _finish_figure(fig, path):
    """Write a figure to ``path`` (atomically) and close it; or return it when no path is given."""
    if path is None:
        return fig
    import matplotlib.pyplot as plt
    atomic_write(Path(path), lambda f: fig.savefig(f, format="png", dpi=110))
    plt.close(fig)
    return Path(path)


def plot_codebooks(pim: ProcessingImageModule, path=None):
    """The layer-1 prototypes as small images: one panel per camera and colour plane, a row of
    tiles per class of region (its prototypes side by side), each tile the 10x10 plane a
    prototype stands for."""
    import matplotlib.pyplot as plt
    r = pim.cameras.settings.reduced
    fig, axes = plt.subplots(1, 6, figsize=(13, 5.0), layout="constrained")
    for ax, net, name in zip(axes, pim.region.layer1, PLANE_NAMES):
        rows, cols = net.grid
        pixels = np.clip(net.codebook * net.scale + net.mean, 0, 255)      # back to grey levels
        mosaic = np.full((rows * (r + 1) - 1, cols * (r + 1) - 1), np.nan)
        order = sorted(range(rows), key=lambda i: pim.classes[net.labels[i * cols]])
        for k, proto in enumerate(pixels):
            i, j = divmod(k, cols)
            i = order.index(i)                                              # rows in the classes' order
            mosaic[i * (r + 1):i * (r + 1) + r, j * (r + 1):j * (r + 1) + r] = proto.reshape(r, r)
        ax.imshow(mosaic, cmap=plt.get_cmap("gray").with_extremes(bad="white"), vmin=0, vmax=255,
                  interpolation="nearest", aspect="auto")
        ax.set_title(name, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks(np.arange(rows) * (r + 1) + r / 2 - 0.5,
                      [pim.classes[net.labels[i * cols]] if name.startswith("left red") else ""
                       for i in order], fontsize=7)
    axes[0].set_ylabel("class of region (a row of prototypes each)")
    fig.suptitle(f"layer-1 LVQ codebooks of the Region Classifier, map {pim.map.name!r}", fontsize=10)
    return _finish_figure(fig, path)


def plot_confusion(result: dict, path=None):
    """The confusion matrix of an evaluate_pim result: true class of region down, read class across."""
    import matplotlib.pyplot as plt
    c, labels = result["confusion"], list(result["classes"])
    fig, ax = plt.subplots(figsize=(7, 6.2), layout="constrained")
    shares = c / np.maximum(c.sum(axis=1, keepdims=True), 1)
    im = ax.imshow(shares, cmap="Blues", vmin=0, vmax=1)
    for (i, j), v in np.ndenumerate(c):
        if v:
            ax.text(j, i, str(v), ha="center", va="center", fontsize=6,
                    color="white" if shares[i, j] > 0.5 else "black")
    ax.set_xticks(range(len(labels)), labels, fontsize=7, rotation=60, ha="right")
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlabel("read as")
    ax.set_ylabel("true class of region")
    ax.set_title(f"Region Classifier, map {result.get('map', '?')!r}, {result['n']} held-out entry views: "
                 f"{100 * result['class_of_region']:.1f}% right (1-NN baseline {100 * result['baseline']:.1f}%)",
                 fontsize=9)
    fig.colorbar(im, ax=ax, label="share of the true class's views", shrink=0.8)
    return _finish_figure(fig, path)


def plot_view_classes(pim, regions=None, n: int = 300, seed: int = 0, path=None):
    """How the classes of view fall over heading and distance to the walls: one panel per region
    (by default the first region of every kind), n random poses each; below, the distance
    profile each class of view stands for (its Kohonen unit)."""
    import matplotlib.pyplot as plt
    if regions is None:
        regions = [next(r.label for r in pim.map.regions if r.kind == k)
                   for k in REGION_KINDS if any(r.kind == k for r in pim.map.regions)]
    K, vq = pim.view.settings.n_classes, pim.view.vq
    fig = plt.figure(figsize=(3.6 * len(regions) + 1, 6.4), layout="constrained")
    grid = fig.add_gridspec(2, len(regions), height_ratios=[1.5, 1])
    cmap = plt.get_cmap("tab10" if K <= 10 else "tab20", K)
    for k, label in enumerate(regions):
        ax = fig.add_subplot(grid[0, k], sharey=fig.axes[0] if k else None)
        d = view_class_map(pim, label, n, seed)
        ax.scatter(d["heading"], d["wall_distance"], c=cmap(d["view_class"]), s=12)
        reg = pim.map.region(label)
        ax.set_title(f"region {reg.label} ({reg.kind.replace('_', '-')}, open {reg.openings})", fontsize=9)
        ax.set_xlabel("heading [degrees from east]")
        ax.set_xticks([-180, -90, 0, 90, 180])
        if k == 0:
            ax.set_ylabel("distance to the nearest wall [m]")
    ax = fig.add_subplot(grid[1, :])
    profiles = np.exp(vq.codebook * vq.scale + vq.mean)                # units back to metres
    for c, profile in enumerate(profiles):
        ax.plot(profile, marker="o", color=cmap(c), label=f"class {c} ({vq.counts[c]} views)")
    ax.set_yscale("log")
    ticks = [t for t in (0.25, 0.5, 1, 2, 5, 10) if profiles.min() / 1.5 <= t <= profiles.max() * 1.5]
    ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.minorticks_off()
    ax.set_xticks(range(len(profiles[0])))
    ax.set_xlabel("column band of the image (0 = left edge)")
    ax.set_ylabel("distance [m]")
    ax.set_title("the distance profile each class of view stands for (colours as above)", fontsize=9)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5), title="class of view", title_fontsize=8)
    fig.suptitle("classes of view (Kohonen VQ over the stereo distance profile)", fontsize=10)
    return _finish_figure(fig, path)


def running_mean(values, window: int) -> np.ndarray:
    """The mean of each value and the ``window - 1`` before it (fewer at the start), (N,)."""
    values = np.asarray(values, dtype=float)
    sums = np.cumsum(np.concatenate([[0.0], values]))
    n = np.arange(1, len(values) + 1)
    first = np.maximum(0, n - window)
    return (sums[n] - sums[first]) / (n - first)


PAPER_WINDOW = 20
"""Activations in the running mean of the paper's Figures 4-8 (the same in every one, so they compare)."""


def plot_activations(activations: Sequence[Activation], path=None, title: str = "", what: str = "reward",
                     window: int = PAPER_WINDOW, xlim: tuple | None = None, ylim: tuple | None = None,
                     note: str | None = None):
    """One of the paper's Figures 4-8: each activation's reward (or contacts) as a dot, in order,
    with the running mean of ``window`` activations as a line.

    xlim, ylim: the axes' ranges (plot_paper_figures gives figures that compare the same ones);
    note: a line of text under the title. Writes it to ``path`` (and returns the path), or
    returns the matplotlib Figure.
    """
    import matplotlib.pyplot as plt
    if what not in ("reward", "contacts"):
        raise NavmemError(f"plot_activations: what = {what!r}; choose 'reward' or 'contacts'")
    check_range("plot_activations", "window", window, 1, None, integer=True)
    values = np.array([getattr(a, what) for a in activations], dtype=float)
    fig, ax = plt.subplots(figsize=(7.5, 3.2), layout="constrained")
    n = np.arange(1, len(values) + 1)
    if what == "reward":
        ax.axhline(0, color="0.3", lw=0.8)
        colours = np.where(values >= 0, "tab:blue", "tab:red")
    else:
        colours = "tab:orange"
    ax.scatter(n, values, s=12, c=colours, alpha=0.55, linewidths=0, label="one activation", zorder=2)
    if len(values):
        ax.plot(n, running_mean(values, window), color="k", lw=1.3, label=f"mean of the last {window}", zorder=3)
        ax.legend(fontsize=8, loc="lower right" if what == "reward" else "upper right")
    ax.set_xlabel("activation")
    ax.set_ylabel("reward of the activation" if what == "reward" else "decisions touching a wall")
    ax.set_title(title + (f"\n{note}" if note else ""), fontsize=10)
    ax.set_xlim(xlim or (0.5, max(1, len(values)) + 0.5))
    if ylim is not None:
        ax.set_ylim(ylim)
    ax.grid(axis="y", color="0.92")
    return _finish_figure(fig, path)


def _shared_range(*series, pad: float = 0.05) -> tuple:
    """One y range that holds every value of every series (and 0), padded."""
    values = np.concatenate([np.asarray(v, dtype=float) for v in series if len(v)] or [np.zeros(1)])
    low, high = min(0.0, float(values.min())), max(0.0, float(values.max()))
    span = (high - low) or 1.0
    return low - pad * span, high + pad * span


def plot_paper_figures(out_dir, cross_learning: Sequence[Activation], cross_testing: Sequence[Activation],
                       right_learning: Sequence[Activation], window: int = PAPER_WINDOW) -> dict:
    """The paper's Figures 4-8 into ``out_dir``, drawn to compare: every learning figure (4, 5, 8)
    on one x range, the testing ones (6, 7) on another; every reward figure (4, 6, 8) on one y
    range and both contact figures (5, 7) on another; one running-mean window in all.

    A testing figure where no activation touched a wall says so: the kept table crosses the
    corridor without a contact, which is the result (learning's contacts, on the same axes in
    Figure 5, are what it learned away). Returns {file name: path}.
    """
    out = Path(out_dir)
    learn_x = (0.5, max(len(cross_learning), len(right_learning), 1) + 0.5)
    test_x = (0.5, max(len(cross_testing), 1) + 0.5)
    reward = lambda acts: [a.reward for a in acts]
    contacts = lambda acts: [a.contacts for a in acts]
    reward_y = _shared_range(reward(cross_learning), reward(cross_testing), reward(right_learning))
    contact_y = _shared_range(contacts(cross_learning), contacts(cross_testing))
    touched = sum(a.contacts > 0 for a in cross_testing)
    test_note = (f"no test activation touched a wall (0 of {len(cross_testing)})" if not touched else
                 f"{touched} of {len(cross_testing)} test activations touched a wall")
    figures = {
        "fig4_cross_corridor_learning_reward.png": (cross_learning, "reward", "Fig. 4: cross corridor, learning",
                                                    learn_x, reward_y, None),
        "fig5_cross_corridor_learning_contacts.png": (cross_learning, "contacts",
                                                      "Fig. 5: cross corridor, contacts while learning",
                                                      learn_x, contact_y, None),
        "fig6_cross_corridor_testing_reward.png": (cross_testing, "reward", "Fig. 6: cross corridor, testing",
                                                   test_x, reward_y, None),
        "fig7_cross_corridor_testing_contacts.png": (cross_testing, "contacts",
                                                     "Fig. 7: cross corridor, contacts while testing",
                                                     test_x, contact_y, test_note),
        "fig8_curve_right_learning_reward.png": (right_learning, "reward", "Fig. 8: turn right in a curve, learning",
                                                 learn_x, reward_y, None),
    }
    return {name: plot_activations(acts, out / name, title, what, window, xlim, ylim, note)
            for name, (acts, what, title, xlim, ylim, note) in figures.items()}


def plot_sweep(result: SweepResult, path=None, metric: str | None = None):
    """The aggregate as a figure: a panel per behaviour, each setting's seeds as dots and their mean
    with its 95% interval as a bar. Writes it to ``path`` (and returns the path), or returns the Figure."""
    import matplotlib.pyplot as plt
    metric = metric or result.spec.metric
    table = sweep_table(result, metric)
    names = list(dict.fromkeys(r["behaviour"] for r in table))
    ncols = min(3, len(names))
    nrows = -(-len(names) // ncols)
    settings = result.spec.settings()
    fig, axes = plt.subplots(nrows, ncols, figsize=(1.0 + max(3.2, 0.9 * len(settings)) * ncols, 3.0 * nrows),
                             layout="constrained", squeeze=False, sharey=metric == "success")
    labels = ["\n".join(f"{a}={v}" for a, v in s) for s in settings]
    for ax, name in zip(axes.flat, names):
        rows = [r for r in table if r["behaviour"] == name]
        for x, r in enumerate(rows):
            spread = np.linspace(0.12, 0.3, len(r["values"])) if len(r["values"]) > 1 else [0.2]
            ax.plot(x + np.asarray(spread), r["values"], "o", ms=3, color="0.55", zorder=1)   # beside the bar
            if not math.isnan(r["low"]):
                ax.errorbar(x, r["mean"], yerr=[[r["mean"] - r["low"]], [r["high"] - r["mean"]]], fmt="none",
                            ecolor="tab:blue", elinewidth=2, capsize=5, zorder=2)
            ax.plot(x, r["mean"], "D", color="tab:blue", ms=6, zorder=3)
        ax.set_xticks(range(len(rows)), labels, fontsize=8)
        ax.set_xlim(-0.6, len(rows) - 0.4)
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.grid(axis="y", color="0.9")
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    if metric == "success":                       # one scale: the whole range of a fraction, and any interval beyond
        ends = [v for r in table for v in (r["low"], r["high"], *r["values"]) if not math.isnan(v)]
        low, high = min([0.0] + ends), max([1.0] + ends)
        axes[0, 0].set_ylim(low - 0.05 * (high - low), high + 0.05 * (high - low))
    for ax in axes[:, 0]:
        ax.set_ylabel(metric.replace("_", " "))
    import textwrap
    n, width = result.spec.seeds, max(40, int(14 * fig.get_figwidth()))      # characters the figure holds
    title = (f"{result.spec.experiment}: {SWEEP_METRICS[metric]}; mean and 95% interval over {n} seeds "
             f"(dots: seeds); {result.spec.iterations} decisions of learning, {result.spec.tests} tests")
    fig.suptitle(textwrap.fill(title, width), fontsize=9)
    return _finish_figure(fig, path)


def plot_curves(table: list, path=None, title: str = "", panel: str = "rewards"):
    """Learning curves with bands (a curve_table): a panel per behaviour (and per value of the setting
    ``panel``, e.g. the reward set, when the table varies it), a line per other setting: the mean
    greedy success over seeds at every budget on a log scale of decisions, its 95% interval as a
    band, and the 90% level as a dotted line. Writes it to ``path``, or returns the Figure."""
    import matplotlib.pyplot as plt
    key = lambda e: (e["behaviour"], e["setting"].get(panel))
    panels = list(dict.fromkeys(key(e) for e in table))
    ncols = min(2, len(panels))
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.4 * nrows), layout="constrained",
                             squeeze=False, sharey=True)
    colours = plt.get_cmap("tab10")
    lines = list(dict.fromkeys(tuple((k, v) for k, v in e["setting"].items() if k != panel) for e in table))
    for ax, (behaviour, value) in zip(axes.flat, panels):
        for e in table:
            if key(e) != (behaviour, value):
                continue
            line = tuple((k, v) for k, v in e["setting"].items() if k != panel)
            c = colours(lines.index(line) % 10)
            low, high = np.array(e["interval"]).T
            ax.fill_between(e["budgets"], low, high, color=c, alpha=0.15, lw=0)
            label = ", ".join(f"{k}={v}" for k, v in line) or "all"
            ax.plot(e["budgets"], e["mean"], "o-", color=c, ms=3, lw=1.4, label=f"{label} (AUC {e['auc']:.2f})")
        ax.axhline(0.9, color="0.5", ls=":", lw=1)
        ax.set_xscale("log")
        budgets = table[0]["budgets"]
        ax.set_xticks(budgets, [f"{b:,}" for b in budgets], fontsize=7)
        ax.minorticks_off()
        ax.set_ylim(-0.02, 1.02)
        ax.grid(color="0.92")
        shown = REWARD_SET_NAMES.get(value, value) if panel == "rewards" else value
        what = behaviour.replace("_", " ") + (f", {panel} {shown}" if value is not None else "")
        ax.set_title(what, fontsize=9)
        ax.set_xlabel("decisions of learning")
        ax.legend(fontsize=6.5, loc="lower right")
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("greedy test success")
    n = max(e["n"] for e in table)
    fig.suptitle((title + "\n" if title else "") + f"mean over {n} seeds, band: 95% bootstrap interval over seeds",
                 fontsize=9)
    return _finish_figure(fig, path)


def plot_upper(curves: list, path=None, title: str = ""):
    """The upper level learning (upper_level_curve results): success per block of tasks with its Wilson
    band, and activations and region changes per task against the shortest route, a line per condition."""
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.4), layout="constrained")
    for k, curve in enumerate(curves):
        x = [b["tasks"] for b in curve["blocks"]]
        low, high = np.array([b["interval"] for b in curve["blocks"]]).T
        c = plt.get_cmap("tab10")(k)
        left.fill_between(x, low, high, color=c, alpha=0.15, lw=0)
        left.plot(x, [b["success"] for b in curve["blocks"]], "o-", ms=3, color=c, label=curve["condition"])
        right.plot(x, [b["activations"] for b in curve["blocks"]], "o-", ms=3, color=c, label=curve["condition"])
        right.plot(x, [b["regions"] for b in curve["blocks"]], "--", color=c, lw=1)
        right.plot(x, [b["shortest"] for b in curve["blocks"]], ":", color=c, lw=1)
    left.set_ylim(-0.02, 1.02)
    left.set_ylabel("success of the block's tasks")
    right.set_ylabel("per task")
    right.set_title("activations (solid), region changes (dashed), shortest route (dotted)", fontsize=8)
    for ax in (left, right):
        ax.set_xlabel("navigation tasks learned from")
        ax.grid(color="0.92")
        ax.legend(fontsize=7)
    fig.suptitle((f"{title}: " if title else "") + "the upper level learning; band: Wilson 95% interval of each block",
                 fontsize=9)
    return _finish_figure(fig, path)


# -- Inspecting learners: Q-tables and the updates that made them ---------------


def _q_table_from_arrays(a: dict) -> tuple:
    """(name, inputs, q) of a learner file, without building its world: enough to look at the table.
    q is the table the behaviour acts by: the one train_behaviour(keep_best=...) kept, if it kept one."""
    meta = json.loads(str(a["meta"]))
    q = (a["kept_q"] if "kept_q" in a and a["kept_q"].size else a["q"]).astype(float)
    if q.ndim != 4 or q.shape[1] != len(CONTACT_CLASSES) or q.shape[3] != len(ACTIONS):
        raise ValueError(f"its Q-table is {q.shape}, not (views, {len(CONTACT_CLASSES)}, arcs, {len(ACTIONS)})")
    inputs = tuple(name for name, n in zip(("class_of_view", "class_of_contact", "class_of_turned_angle"),
                                           q.shape[:3]) if n > 1 or name == "class_of_contact")
    return meta["behaviour"], inputs, q


def _q_tables(what) -> list:
    """[(name, inputs, q)] from a BehaviourLearner, a {name: learner} dict, learner files or a folder of them."""
    if isinstance(what, BehaviourLearner):
        return [(what.behaviour.name, what.behaviour.inputs, what.q)]
    if isinstance(what, dict):
        what = list(what.values())
    if isinstance(what, (str, Path)):
        what = [what]
    out = []
    for item in what:
        if isinstance(item, BehaviourLearner):
            out.append((item.behaviour.name, item.behaviour.inputs, item.q))
        elif Path(item).is_dir():
            files = sorted(Path(item).glob("*.npz"))
            if not files:
                raise NavmemError(f"{item}: a folder with no learner files (.npz) in it")
            out.extend(_q_tables(files))
        else:
            out.append(read_model_file(item, LEARNER_FORMAT, LEARNER_VERSION, "behaviour's learned table",
                                        "from save_learner or `navmem reproduce`", _q_table_from_arrays))
    if not out:
        raise NavmemError("no learners to show")
    return out


def state_label(s: tuple, inputs: Sequence[str]) -> str:
    """A behaviour state (view, contact - NO_CONTACT, turned) as text, only the inputs it uses: 'v3 c6 t7'."""
    parts = [("class_of_view", f"v{s[0]}"), ("class_of_contact", f"c{s[1] + NO_CONTACT}"),
             ("class_of_turned_angle", f"t{s[2]}")]
    return " ".join(text for name, text in parts if name in inputs)


def plot_q_tables(learners, path=None, states: str = "visited"):
    """Q-tables as heatmaps, one per behaviour: states (class of view x contact x turned angle) down,
    actions across, the greedy action of each state dotted.

    learners: a BehaviourLearner, a {name: learner} dict (as train_robot returns), learner files
    (.npz from save_learner) or a folder of them (`navmem reproduce` writes DIR/tables); from a
    file, the table the behaviour acts by (the one training kept, with keep_best).
    states: 'visited' (only the states whose values learning changed) or 'all'.
    Writes the figure to ``path`` (and returns the path), or returns the Figure.
    """
    import matplotlib.pyplot as plt
    check_choice("plot_q_tables", "states", states, ("visited", "all"))
    tables = _q_tables(learners)
    cols = min(5, len(tables))
    rows = -(-len(tables) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols + 0.6, 4.2 * rows), layout="constrained",
                             squeeze=False)
    short = [n.replace("spin_", "spin ").replace("curve_", "curve ") for n in ACTION_NAMES]
    for ax, (name, inputs, q) in zip(axes.flat, tables):
        cells = list(np.ndindex(q.shape[:3]))
        if states == "visited":
            cells = [s for s in cells if np.any(q[s] != 0)]
        ax.set_title(f"{name.replace('_', ' ')}\n{len(cells)} of {int(np.prod(q.shape[:3]))} states "
                     + ("visited" if states == "visited" else ""), fontsize=8)
        ax.set_xticks(range(len(ACTIONS)), short, rotation=90, fontsize=7)
        if not cells:
            ax.set_yticks([])
            ax.text(0.5, 0.5, "nothing learned yet", transform=ax.transAxes, ha="center", fontsize=8)
            continue
        values = np.array([q[s] for s in cells])
        top = max(float(np.abs(values).max()), 1e-9)
        im = ax.imshow(values, cmap="RdBu_r", vmin=-top, vmax=top, aspect="auto", interpolation="nearest")
        best = values.argmax(axis=1)
        ax.plot(best, np.arange(len(cells)), "k.", ms=3)
        every = max(1, -(-len(cells) // 40))                # at most 40 row labels
        ax.set_yticks(range(0, len(cells), every), [state_label(cells[k], inputs) for k in range(0, len(cells), every)],
                      fontsize=6)
        fig.colorbar(im, ax=ax, shrink=0.6, pad=0.01).ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[len(tables):]:
        ax.set_axis_off()
    contacts = ", ".join(f"c{k} {name}" for k, name in CONTACT_CLASSES.items())
    fig.suptitle("Q-tables: state (v class of view, c class of contact, t class of turned angle) x action; "
                 f"dot = greedy action\nclasses of contact: {contacts}", fontsize=9)
    return _finish_figure(fig, path)


def plot_trace(trace: Sequence[Update], path=None, step: int = -1, inputs: Sequence[str] = BEHAVIOUR_INPUTS):
    """Which cells Dyna touched: every cell of the trace with its number of updates, the cells of
    Dyna step ``step`` (the real update, square; its planning updates, numbered), and the size of
    the real and planning changes along the trace. ``inputs``: the behaviour's, for the state labels.
    Writes the figure to ``path`` (and returns the path), or returns the Figure.
    """
    import matplotlib.pyplot as plt
    steps = dyna_steps(trace)
    if not steps:
        raise NavmemError("the trace is empty: learn with trace=[] given, e.g. learner.learn(200, trace=log)")
    if not -len(steps) <= step < len(steps):
        raise NavmemError(f"plot_trace: step {step} is out of range: the trace has {len(steps)} Dyna steps")
    states = sorted({u.state for u in trace})
    row = {s: k for k, s in enumerate(states)}
    counts = np.zeros((len(states), len(ACTIONS)))
    for u in trace:
        counts[row[u.state], u.action] += 1
    fig, (ax, ch) = plt.subplots(1, 2, figsize=(11, max(4.0, 0.16 * len(states) + 1.5)), layout="constrained",
                                 gridspec_kw={"width_ratios": [1, 1.4]})
    im = ax.imshow(counts, cmap="Greys", aspect="auto", interpolation="nearest", vmin=0)
    real, planning = steps[step]
    number = step % len(steps) + 1
    ax.add_patch(plt.Rectangle((real.action - 0.5, row[real.state] - 0.5), 1, 1, fill=False, ec="tab:red", lw=2.5,
                               label="real update"))
    for k, u in enumerate(planning, start=1):
        ax.text(u.action, row[u.state], str(k), ha="center", va="center", fontsize=7, color="white",
                bbox={"boxstyle": "circle,pad=0.2", "fc": "tab:blue", "ec": "none"})
    ax.plot([], [], "o", color="tab:blue", label="planning updates, in order")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.12))
    ax.set_xticks(range(len(ACTIONS)), ACTION_NAMES, rotation=90, fontsize=7)
    every = max(1, -(-len(states) // 50))
    ax.set_yticks(range(0, len(states), every), [state_label(states[k], inputs) for k in range(0, len(states), every)],
                  fontsize=6)
    fig.colorbar(im, ax=ax, shrink=0.6, label="updates of the cell in the whole trace")
    ax.set_title(f"Dyna step {number} of {len(steps)}: 1 real update, {len(planning)} planning updates", fontsize=9)
    n = np.arange(1, len(steps) + 1)
    k = max(1, len(steps) // 30)                         # a running mean shows the trend under the noise
    for values, colour, label in (([abs(r.new - r.old) for r, _ in steps], "tab:red", "real update"),
                                  ([sum(abs(u.new - u.old) for u in p) for _, p in steps], "tab:blue",
                                   "its planning updates (sum)")):
        ch.plot(n, values, color=colour, lw=0.6, alpha=0.35)
        ch.plot(n[k - 1:], running_mean(values, k)[k - 1:], color=colour, lw=1.6,
                label=f"{label}, mean of {k}")
    ch.axvline(number, color="0.5", lw=0.8, ls="--")
    ch.set_xlabel("Dyna step (one decision)")
    ch.set_ylabel("|new - old| of Q")
    ch.set_yscale("symlog", linthresh=0.01)
    ch.set_ylim(bottom=0)
    ch.legend(fontsize=7)
    ch.set_title(f"{sum(len(p) for _, p in steps)} planning updates over {len(steps)} real ones", fontsize=9)
    contacts = ", ".join(f"c{k} {name}" for k, name in CONTACT_CLASSES.items())
    fig.suptitle(f"states: v class of view, c class of contact ({contacts}), t class of turned angle", fontsize=8)
    return _finish_figure(fig, path)


def plot_aliasing(result: dict, path=None):
    """An aliasing() result: per behaviour, how often a policy that sees only its percepts must be
    wrong, without and with the turned angle; and, per region kind, how that falls with the number
    of arcs. Writes the figure to ``path`` (and returns the path), or returns the Figure."""
    import matplotlib.pyplot as plt
    rows = sorted(result["rows"], key=lambda r: (REGION_KINDS.index(r.kind), r.behaviour))
    fig, (ax, sw) = plt.subplots(1, 2, figsize=(12.5, 5.2), layout="constrained",
                                 gridspec_kw={"width_ratios": [1.6, 1]})
    n = np.arange(len(rows))
    ax.bar(n - 0.2, [100 * r.wrong for r in rows], 0.4, color="0.6", label="without memory")
    ax.bar(n + 0.2, [100 * r.wrong_memory for r in rows], 0.4, color="tab:blue",
           label=f"with the turned angle ({result['arcs']} arcs)")
    ax.plot(n - 0.2, [100 * r.ambiguous for r in rows], "_", color="0.3", ms=11, mew=2)
    ax.plot(n + 0.2, [100 * r.ambiguous_memory for r in rows], "_", color="navy", ms=11, mew=2,
            label="situations in ambiguous percept groups")
    ax.set_xticks(n, [f"{r.behaviour.replace('_', ' ')} ({'at sight' if 'class_of_view' in r.inputs else 'blind'})"
                      for r in rows], rotation=55, ha="right", fontsize=7)
    ax.set_ylabel("situations [%]")
    ax.set_ylim(0, 118)
    ax.set_yticks(range(0, 101, 20))
    ax.legend(fontsize=7, loc="upper center", ncol=3)
    ax.set_title("bars: situations where a policy that sees only the percept must be wrong", fontsize=9)
    for kind, curve in result["sweep"].items():
        arcs, _, wrong = zip(*curve)
        sw.plot(arcs, [100 * w for w in wrong], "o-", ms=4, lw=2.2 if kind == "all" else 1.2,
                color="k" if kind == "all" else None,
                label="all behaviours" if kind == "all" else kind.replace("_", "-"))
    sw.set_xscale("log", base=2)
    sw.set_xticks(arcs, [str(a) for a in arcs])
    sw.axvline(result["arcs"], color="0.6", ls="--", lw=0.8)
    sw.set_xlabel("arcs of turned angle (1 = no memory)")
    sw.set_ylabel("situations a policy must get wrong [%]")
    sw.set_ylim(bottom=0)
    sw.legend(fontsize=7)
    sw.set_title("how much memory helps, by region kind", fontsize=9)
    fig.suptitle(result["verdict"], fontsize=9)
    return _finish_figure(fig, path)


# =============================================================================
# 10. Front ends: pictures, demo, bench, soak and the command line
# =============================================================================
# matplotlib is imported inside the functions that plot, so that `import
# navmem` stays quick and never chooses a plotting backend for you.


def plot_view(world: World, path=None, trajectory=None, title: str | None = None):
    """A figure of the robot's situation: the map from above with the robot,
    its field of view and the region labels, beside both camera images, their
    10x10 reductions and the depth of every column.

    Returns the matplotlib Figure; writes it to ``path`` when one is given.
    """
    import matplotlib.pyplot as plt
    m, pose = world.map, world.pose
    view = world.see()
    cams = world.cameras
    fig = plt.figure(figsize=(10.5, 5.2), layout="constrained")
    grid = fig.add_gridspec(3, 3, width_ratios=[1.35, 1, 1], height_ratios=[1, 1, 0.6])
    ax = fig.add_subplot(grid[:, 0])
    ax.imshow(top_view(m, pose, trajectory, camera=cams.settings, labels=False, radius=world.robot.radius),
              extent=(0, m.width, 0, m.height))
    for reg in m.regions:
        ax.text(*reg.centre, reg.label, ha="center", va="center", fontsize=8, color="0.25")
    reg = world.region
    x, y, th = pose
    ax.set_title(f"map {m.name!r} at ({x:.2f} m, {y:.2f} m, {math.degrees(th):.0f} deg)\n"
                 f"region {reg.label if reg else '-'}{f' ({reg.kind})' if reg else ''}, "
                 f"class of contact {world.class_of_contact} ({CONTACT_CLASSES[world.class_of_contact]})", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    for k, (name, img) in enumerate((("left camera", view.left), ("right camera", view.right))):
        big = fig.add_subplot(grid[0, 1 + k])
        big.imshow(img)
        big.set_title(f"{name} {img.shape[1]}x{img.shape[0]}", fontsize=9)
        small = fig.add_subplot(grid[1, 1 + k])
        red = cams.reduce(img)
        small.imshow(red, interpolation="nearest")
        small.set_title(f"reduced to {red.shape[1]}x{red.shape[0]}", fontsize=9)
        for a in (big, small):
            a.set_xticks([])
            a.set_yticks([])
    depth = fig.add_subplot(grid[2, 1:])
    depth.plot(view.depth_left, label="left")
    depth.plot(view.depth_right, label="right", linestyle="--")
    depth.set_xlabel("image column [px]")
    depth.set_ylabel("depth [m]")
    depth.legend(fontsize=8, loc="upper right")
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def belief_image(map: Map, belief, pose=None, true: str | None = None, scale: int = 6, **top) -> np.ndarray:
    """The map from above (top_view) with every region tile shaded by the belief that the robot is
    in it (Σ over its sides of b(region, side), darker orange for more, relative to the most likely
    region) and its share written in; the true region, if given, framed in green. ``top``: more of
    top_view's arguments (segments, outline, camera, radius). An RGB array."""
    b = np.asarray(belief, float)
    where = places(map)
    if b.shape != (len(where),):
        raise NavmemError(f"a belief over map {map.name!r} has {len(where)} places (places(map)), not {b.shape}")
    outline = {**top.pop("outline", None or {}), **({true: (30, 160, 60)} if true is not None else {})}
    img = top_view(map, pose=pose, scale=scale, labels=False, outline=outline, **top).astype(float)
    share = {label: 0.0 for label in map.labels}
    for (label, _), p in zip(where, b):
        share[label] += p
    top = max(share.values()) or 1.0
    ts, c = map.settings.tile_size, map.settings.cell_size
    h = img.shape[0]
    for reg in map.regions:
        x0, y0 = (reg.centre[0] - ts / 2) / c * scale, h - (reg.centre[1] + ts / 2) / c * scale
        r0, c0, n = int(round(y0)), int(round(x0)), int(round(ts / c * scale))
        a = 0.75 * share[reg.label] / top
        tile = img[r0:r0 + n, c0:c0 + n]
        tile[:] = (1 - a) * tile + a * np.array([235, 120, 20])
    from PIL import Image, ImageDraw
    im = Image.fromarray(np.clip(img, 0, 255).astype(np.uint8))
    draw = ImageDraw.Draw(im)
    for reg in map.regions:
        x, y = reg.centre[0] / c * scale, h - reg.centre[1] / c * scale
        draw.text((x, y - 6), reg.label, fill=(40, 40, 40), anchor="mm")
        if share[reg.label] >= 0.005:
            draw.text((x, y + 7), f"{100 * share[reg.label]:.0f}%", fill=(0, 0, 0), anchor="mm")
    return np.asarray(im)


def plot_belief_steps(map: Map, beliefs: Sequence, truths: Sequence | None = None, titles: Sequence | None = None,
                      path=None, cols: int = 4):
    """One panel per belief (belief_image): the map shaded by where the robot believes it is, e.g.
    after every region crossing; ``truths`` the true region of each, framed."""
    import matplotlib.pyplot as plt
    n = len(beliefs)
    if n == 0:
        raise NavmemError("plot_belief_steps needs at least one belief")
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, min(cols, n), figsize=(3.4 * min(cols, n), 3.1 * rows), layout="constrained",
                             squeeze=False)
    for k, ax in enumerate(axes.ravel()):
        ax.axis("off")
        if k < n:
            ax.imshow(belief_image(map, beliefs[k], true=None if truths is None else truths[k], scale=4))
            ax.set_title(titles[k] if titles is not None else f"after {k} crossings", fontsize=9)
    fig.suptitle(f"where am I? the belief over the regions of map {map.name!r} (the true region framed)",
                 fontsize=10)
    return _finish_figure(fig, path)


def close_figures() -> None:
    """Close every open matplotlib figure, if pyplot was imported at all: the lab's commands call it after
    writing their pictures, so that a long run does not keep every figure it drew."""
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


def _figure_png(fig) -> bytes:
    """A matplotlib Figure as PNG bytes, the figure closed (for _repr_png_)."""
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return buf.getvalue()


def _png_bytes(image: np.ndarray) -> bytes:
    """An RGB array as PNG bytes (for _repr_png_)."""
    from PIL import Image
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def _stereo_pair(view: StereoView) -> np.ndarray:
    """Both camera images side by side, a white gap between them."""
    gap = np.full((view.left.shape[0], 4, 3), 255, np.uint8)
    return np.concatenate([view.left, gap, view.right], axis=1)


def add_notebook_pictures() -> None:
    """Give navmem's objects their pictures in a notebook (``_repr_png_``): a Map and a World from
    above (top_view), a StereoView's two images, a ProcessingImageModule's first-layer codebooks
    (plot_codebooks) and a BehaviourLearner's Q-tables (plot_q_tables). navmem.py draws no picture
    of its own; importing navmem_lab calls this."""
    Map._repr_png_ = lambda self: _png_bytes(top_view(self))
    World._repr_png_ = lambda self: _png_bytes(top_view(self.map, self.pose, camera=self.cameras.settings,
                                                        radius=self.robot.radius))
    StereoView._repr_png_ = lambda self: _png_bytes(_stereo_pair(self))
    ProcessingImageModule._repr_png_ = lambda self: _figure_png(plot_codebooks(self))
    BehaviourLearner._repr_png_ = lambda self: _figure_png(plot_q_tables(self))
