"""navmem_lab.training: the labelled views the Processing Image Module learns from, and train_pim.

The paper trains the module by "supervised learning of some paths": the robot is led along its
routes and every view is labelled with its region. We sample poses instead of driving, the same
number in every region: make_view_data (anywhere, headings facing out through one of the region's
openings, as on a path: the View Classifier's), make_entry_views (on entering a region by each of
its sides, facing in: the Region Classifier's, labelled with their class of region) and
make_views_at (given poses). Every image is spoiled with sensor noise, then reduced as the cameras
reduce it. views_rng gives each split (train, val, test, ...) its own stream, so that no two splits
share a pose. train_pim makes the views and fits both classifiers: a TrainedPIM, which keeps what
it learned from and measures its own confusion of the classes of region (check_trained refuses
any other module where that is needed).

Uses from navmem.py: Map, class_of_region, classes_of_region, SIDE_HEADING, OPPOSITE_SIDE,
SIDE_NAMES, REGION_KINDS, load_map (1. Map); World and wrap_angle (2); StereoCameras,
CameraSettings and grey_levels (3); the classifiers, their settings, distance_profiles and
ProcessingImageModule (4); NavmemError and the checks (0). From the lab: confusion_matrix (stats).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from navmem import (
    OPPOSITE_SIDE,
    REGION_KINDS,
    SIDE_HEADING,
    SIDE_NAMES,
    CameraSettings,
    Map,
    NavmemError,
    ProcessingImageModule,
    RegionClassifier,
    RegionSettings,
    StereoCameras,
    ViewClassifier,
    ViewSettings,
    World,
    check_choice,
    check_flag,
    check_range,
    check_rng,
    class_of_region,
    classes_of_region,
    distance_profiles,
    grey_levels,
    load_map,
    wrap_angle,
)
from navmem_lab.stats import confusion_matrix

HEADING_MODES = ("travel", "uniform")   #: How PIMDataSettings.heading draws a view's heading.
VIEW_SPLITS = ("train", "val", "test", "test_all", "train_entry", "val_entry", "test_entry")  #: The sets of views.


@dataclass(frozen=True)
class PIMDataSettings:
    """How the views the Processing Image Module learns from are sampled and spoiled."""

    per_region: int = 150
    """Training views per region, anywhere in it (the View Classifier's); entry_per_place follows from it."""
    val_per_region: int = 40
    """Validation views a region, anywhere, and entry views a place (TrainedPIM's confusion; to choose
    settings on; never the test views)."""
    test_per_region: int = 40
    """Held-out test views a region, anywhere, and entry views a place, drawn by `navmem pim eval`
    with another seed."""
    margin: float = 0.15
    """Least distance from the robot's centre to its tile's border [m]; the robot's radius
    (0.15) keeps its whole body in the region it is labelled with."""
    heading: str = "travel"
    """'travel': facing out through one of the region's openings (at random) plus
    N(0, heading_sd), as a robot on a path; 'uniform': any heading."""
    heading_sd: float = math.radians(15.0)
    """Spread of travel headings around an opening's direction [rad]."""
    noise: bool = True
    """Spoil every image with sensor noise, so that no test view is a clean copy of a training one."""
    gain_jitter: float = 0.10
    """Brightness gain of each image drawn from U(1 - g, 1 + g): lighting, exposure."""
    pixel_sigma: float = 6.0
    """Standard deviation of the Gaussian noise on every pixel of the 100x100 images [grey levels]."""
    entry_per_place: int | None = None
    """Views on entering a region, facing in, by each of its sides (a place: region, side), that
    the Region Classifier learns from; None: per_region / 2 (75: 3000 views of the paper's 40
    places). The held-out and validation entry views number test_per_region and val_per_region
    a place: a class of region counts as often as the coordinator meets it."""
    entry_depth: tuple = (0.05, 0.35)
    """How far past the border [m] an entry view is taken, uniformly: where an activation that
    crossed the border has ended (region_frames decisions of up to 0.1 m after the crossing)."""
    entry_spread: float = 0.25
    """Up to how far off the corridor's middle [m] an entry view is taken (a robot's lane)."""
    entry_heading_sd: float = math.radians(15.0)
    """Spread of an entry view's heading around straight in [rad], 0 to pi. A wider spread blurs the
    classes into one another: 15 degrees was chosen on validation entry views (docs/guide/pim.rst,
    "How the defaults were chosen")."""

    def __post_init__(self):
        for name in ("per_region", "val_per_region", "test_per_region"):
            check_range("PIMDataSettings", name, getattr(self, name), 1, 100_000, integer=True)
        if self.entry_per_place is not None:
            check_range("PIMDataSettings", "entry_per_place", self.entry_per_place, 1, 100_000, integer=True)
        if isinstance(self.entry_depth, list):              # as JSON gives it back
            object.__setattr__(self, "entry_depth", tuple(self.entry_depth))
        if (not isinstance(self.entry_depth, tuple) or len(self.entry_depth) != 2
                or not all(isinstance(d, (int, float)) for d in self.entry_depth)
                or not 0.0 <= self.entry_depth[0] <= self.entry_depth[1] <= 0.8):
            raise NavmemError(f"PIMDataSettings.entry_depth = {self.entry_depth!r} must be a tuple (near, far) "
                              f"of depths [m] with 0 <= near <= far <= 0.8")
        check_range("PIMDataSettings", "entry_spread", self.entry_spread, 0.0, 0.4)
        check_range("PIMDataSettings", "entry_heading_sd", self.entry_heading_sd, 0.0, math.pi)
        check_range("PIMDataSettings", "margin", self.margin, 0.0, 0.5)
        check_choice("PIMDataSettings", "heading", self.heading, HEADING_MODES)
        check_flag("PIMDataSettings", "noise", self.noise)
        check_range("PIMDataSettings", "heading_sd", self.heading_sd, 0.0, math.pi)
        check_range("PIMDataSettings", "gain_jitter", self.gain_jitter, 0.0, 1.0, high_open=True)
        check_range("PIMDataSettings", "pixel_sigma", self.pixel_sigma, 0.0, 255.0)


@dataclass(repr=False, eq=False)
class ViewData:
    """Labelled views: what the module sees and where it was; arrays indexed by view."""

    images: np.ndarray
    """(N, 2, 10, 10, 3) uint8: left and right images reduced to 10x10 (after the noise)."""
    strips: np.ndarray
    """(N, 2, rows, 100) uint8: the grey rows of the full images that stereo matching uses."""
    region: np.ndarray
    """(N,) int: index of the true region in Map.regions."""
    kind: np.ndarray
    """(N,) int: its kind, as an index into REGION_KINDS."""
    poses: np.ndarray
    """(N, 3) float: x, y [m], theta [rad]."""
    depth: np.ndarray
    """(N, 100) float32: the renderer's true depth of every left-image column [m]."""
    border: np.ndarray
    """(N,) float: distance along the heading to the border of the region's tile [m]."""
    place_class: np.ndarray | None = None
    """(N,) int: the class of region (index into classes_of_region(map)) of a view taken on entering
    a region (make_entry_views); -1 for a view taken anywhere (make_view_data)."""

    def __post_init__(self):
        if self.place_class is None:
            self.place_class = np.full(len(self.region), -1, np.int64)

    def __len__(self):
        return len(self.region)

    def subset(self, index) -> ViewData:
        """The views picked by ``index`` (a mask or integer indices)."""
        return ViewData(*(getattr(self, f.name)[index] for f in dataclasses.fields(self)))

    def __repr__(self):
        return f"ViewData({len(self)} views of {len(np.unique(self.region))} regions)"


def border_distance(map: Map, poses) -> np.ndarray:
    """Distance [m] from each pose (N, 3) along its heading to the border of its region's tile."""
    poses = np.asarray(poses, float).reshape(-1, 3)
    ts = map.settings.tile_size
    out = np.full(len(poses), np.inf)
    for p, q in ((poses[:, 0], np.cos(poses[:, 2])), (poses[:, 1], np.sin(poses[:, 2]))):
        edge = (np.floor(p / ts) + (q > 0)) * ts                   # the tile edge ahead on this axis
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.minimum(out, np.where(q != 0, (edge - p) / q, np.inf))
    return out


def add_sensor_noise(image: np.ndarray, rng: np.random.Generator, gain_jitter: float = 0.1,
                     pixel_sigma: float = 6.0) -> np.ndarray:
    """A noisy copy of a uint8 image: round(clip(g·image + N(0, σ²))), g ~ U(1 - gain_jitter, 1 + gain_jitter)."""
    noisy = image * np.float32(rng.uniform(1 - gain_jitter, 1 + gain_jitter))
    if pixel_sigma > 0:
        noisy += rng.standard_normal(image.shape, dtype=np.float32) * np.float32(pixel_sigma)
    return np.clip(noisy + 0.5, 0, 255).astype(np.uint8)


def _render_views(cameras: StereoCameras, poses, region, rng, s: PIMDataSettings, rows: tuple, progress,
                  place_class=None) -> ViewData:
    """Render, spoil (sensor noise) and reduce the views from ``poses`` in regions ``region``."""
    n, r, (a, b) = len(poses), cameras.settings.reduced, rows
    images = np.empty((n, 2, r, r, 3), np.uint8)
    strips = np.empty((n, 2, b - a, cameras.settings.width), np.uint8)
    depth = np.empty((n, cameras.settings.width), np.float32)
    chunk = 250                                    # views reduced in one call
    seen = np.empty((chunk, 2, cameras.settings.height, cameras.settings.width, 3), np.uint8)
    for k, pose in enumerate(poses):
        view = cameras.render(pose)
        for cam, img in enumerate((view.left, view.right)):
            if s.noise:
                img = add_sensor_noise(img, rng, s.gain_jitter, s.pixel_sigma)
            seen[k % chunk, cam] = img
            strips[k, cam] = grey_levels(img[a:b])
        depth[k] = view.depth_left
        if (k + 1) % chunk == 0 or k + 1 == n:
            first = k - k % chunk
            images[first:k + 1] = cameras.reduce(seen[:k + 1 - first])
        if progress is not None and ((k + 1) % 500 == 0 or k + 1 == n):
            progress(k + 1, n)
    region = np.array(region, np.int64)
    kinds = np.array([REGION_KINDS.index(reg.kind) for reg in cameras.map.regions])
    poses = np.array(poses, float).reshape(-1, 3)
    return ViewData(images, strips, region, kinds[region], poses, depth, border_distance(cameras.map, poses),
                    None if place_class is None else np.array(place_class, np.int64))


def make_view_data(cameras: StereoCameras, per_region: int, rng: np.random.Generator,
                   settings: PIMDataSettings | None = None, rows: tuple | None = None, progress=None,
                   regions: Sequence | None = None) -> ViewData:
    """Sample ``per_region`` free poses in every region (or in ``regions``), render, spoil and label them.

    Each camera image gets its own sensor noise (if settings.noise), then it is
    reduced to 10x10 by the cameras' own (Pillow's bilinear) filter, and its image rows
    ``rows`` (start, stop; by default ViewSettings().rows) are kept in grey
    for stereo matching. ``progress(done, total)`` is called every 500 views
    and at the end.
    """
    s = settings or PIMDataSettings()
    rows = ViewSettings().rows if rows is None else rows
    check_rng(rng)
    world = World(cameras.map, camera=cameras.settings, seed=0)   # only for free poses; our rng draws them
    poses, region = [], []
    for reg in cameras.map.regions if regions is None else [cameras.map.region(r) for r in regions]:
        for _ in range(per_region):
            x, y, theta = world.random_pose(reg.label, rng, s.margin)
            if s.heading == "travel":
                theta = SIDE_HEADING[reg.openings[rng.integers(len(reg.openings))]] + rng.normal(0, s.heading_sd)
            poses.append((x, y, wrap_angle(theta)))
            region.append(reg.index)
    return _render_views(cameras, poses, region, rng, s, rows, progress)


def make_entry_views(cameras: StereoCameras, per_place: int, rng: np.random.Generator,
                     settings: PIMDataSettings | None = None, rows: tuple | None = None, progress=None) -> ViewData:
    """Views taken where the coordinator asks for the class of region: on entering a region, facing in.

    ``per_place`` views for every place (region, side entered by) of the map; each from
    settings.entry_depth past the border, up to settings.entry_spread off the corridor's middle,
    heading in within N(0, entry_heading_sd). The views' place_class is their class of region; the
    noise and the reduction are make_view_data's.
    """
    s = settings or PIMDataSettings()
    rows = ViewSettings().rows if rows is None else rows
    check_rng(rng)
    m = cameras.map
    names = classes_of_region(m)
    world = World(m, camera=cameras.settings, seed=0)
    half, poses, region, place_class = m.settings.tile_size / 2, [], [], []
    for reg, side in ((reg, side) for reg in m.regions for side in "NESW" if side in reg.openings):
        c = names.index(class_of_region(m, reg, side))
        for _ in range(per_place):
            heading = SIDE_HEADING[OPPOSITE_SIDE[side]]
            for _ in range(1000):
                back = half - rng.uniform(*s.entry_depth)
                off = rng.uniform(-s.entry_spread, s.entry_spread)
                x = reg.centre[0] - back * math.cos(heading) - off * math.sin(heading)
                y = reg.centre[1] - back * math.sin(heading) + off * math.cos(heading)
                if world.is_free(x, y):
                    break
            else:
                raise NavmemError(f"no free pose by the {SIDE_NAMES[side]} side of region {reg.label}")
            poses.append((x, y, wrap_angle(heading + rng.normal(0.0, s.entry_heading_sd))))
            region.append(reg.index)
            place_class.append(c)
    return _render_views(cameras, poses, region, rng, s, rows, progress, place_class)


def make_views_at(cameras: StereoCameras, poses, region, place_class, rng: np.random.Generator,
                  settings: PIMDataSettings | None = None, rows: tuple | None = None, progress=None) -> ViewData:
    """Views from given poses (N, 3) in regions ``region`` (indices into Map.regions), labelled with
    their class of region ``place_class`` (indices into classes_of_region): e.g. the frames a robot
    read on its own trajectories past the borders. The noise and the reduction are make_view_data's."""
    s = settings or PIMDataSettings()
    check_rng(rng)
    poses = np.asarray(poses, float).reshape(-1, 3)
    if not len(poses) == len(region) == len(place_class):
        raise NavmemError(f"make_views_at: {len(poses)} poses, {len(region)} regions and {len(place_class)} "
                          "classes of region: one of each a view")
    return _render_views(cameras, [tuple(p) for p in poses], region, rng, s,
                         ViewSettings().rows if rows is None else rows, progress, place_class)


def views_rng(seed: int, split: str) -> np.random.Generator:
    """The generator of one split's views: (seed, split) -> its own stream, so splits never share a pose."""
    return np.random.default_rng([seed, VIEW_SPLITS.index(split)])


class TrainedPIM(ProcessingImageModule):
    """A Processing Image Module with what it was trained from: its views' settings, its seed, the
    training entry views (the flat 1-NN baseline's "codebook") and how long it took.

    Its confusion of the classes of region (region_confusion) is measured on first need, on
    validation entry views (val_per_region a place, split "val_entry": never the training or the
    test views), and kept.
    """

    def __init__(self, map, region, view, baseline: tuple, data: PIMDataSettings, seed: int,
                 camera=None, timings: dict | None = None, confusion=None):
        super().__init__(map, region, view, camera, confusion)
        self.baseline = baseline
        """(images (N, 2, 10, 10, 3) uint8, class of region (N,)) of the training entry views."""
        self.data, self.seed = data, seed
        self.timings = timings or {}
        """Seconds spent making the training views ('data') and fitting ('fit')."""

    def region_confusion(self) -> np.ndarray:
        """C[i, j] = validation entry views of class of region i that the Region Classifier reads as j
        (measured on first need and kept in ``confusion``)."""
        if self.confusion is None:
            val = make_entry_views(self.cameras, self.data.val_per_region, views_rng(self.seed, "val_entry"),
                                   self.data, self.view.settings.rows)
            self.confusion = confusion_matrix(val.place_class, self.region.predict(val.images), len(self.classes))
        return self.confusion

    def __repr__(self):
        return (f"TrainedPIM(map {self.map.name!r}, seed {self.seed}, {len(self.baseline[1])} entry views of "
                f"{len(self.classes)} classes of region, {self.region!r}, {self.view!r})")


def check_trained(pim, owner: str) -> TrainedPIM:
    """Refuse a module that is not a TrainedPIM: what ``owner`` does needs what it was trained from."""
    if not isinstance(pim, TrainedPIM):
        raise NavmemError(f"{owner} needs a TrainedPIM (train_pim or load_pim make one), not "
                          f"{type(pim).__name__}: it reads what the module was trained from")
    return pim


def train_pim(map="paper", seed: int = 0, data: PIMDataSettings | None = None,
              region: RegionSettings | None = None, view: ViewSettings | None = None,
              camera: CameraSettings | None = None, progress=None, count=None) -> TrainedPIM:
    """Make the training views of a map and train a Processing Image Module on them: the Region
    Classifier on views on entering a region (make_entry_views), the View Classifier on views
    anywhere (make_view_data).

    ``seed`` reproduces the views and the training bit for bit;
    ``progress(message)`` reports as it goes, and ``count(done, total)`` as the training views
    render (every 500 views; a progress bar's counts).
    """
    check_range("train_pim", "seed", seed, 0, None, integer=True)
    m = map if isinstance(map, Map) else load_map(map)
    data, region, view = data or PIMDataSettings(), region or RegionSettings(), view or ViewSettings()
    cameras = StereoCameras(m, camera)
    if view.rows[1] > cameras.settings.height:
        raise NavmemError(f"ViewSettings.rows = {view.rows} reach below the {cameras.settings.height}-row images")
    if not view.rows[0] <= cameras.settings.horizon < view.rows[1]:
        raise NavmemError(f"ViewSettings.rows = {view.rows} do not hold the cameras' horizon (row "
                          f"{cameras.settings.horizon:.1f}), where the walls are: take rows around it")
    say = progress or (lambda message: None)
    t0 = time.perf_counter()
    train = make_view_data(cameras, data.per_region, views_rng(seed, "train"), data, view.rows,
                           count or (lambda done, total: say(f"training views: {done}/{total} rendered")))
    entry = make_entry_views(cameras, data.entry_per_place or max(1, data.per_region // 2),
                             views_rng(seed, "train_entry"), data, view.rows,
                             lambda done, total: say(f"entry views: {done}/{total} rendered"))
    t1 = time.perf_counter()
    rng = np.random.default_rng([seed, 99])                                 # the training's own stream
    rc = RegionClassifier.fit(entry.images, entry.place_class, rng, region, say)
    s = cameras.settings
    vc = ViewClassifier.fit(distance_profiles(train.strips, s.focal_px, s.baseline, view),
                            np.random.default_rng([seed, 98]), view)       # its own: the same whatever the RC
    say(f"view classifier: {view.n_classes} classes of view")
    t2 = time.perf_counter()
    return TrainedPIM(m, rc, vc, (entry.images, entry.place_class), data, seed, camera,
                      {"data": t1 - t0, "fit": t2 - t1})
