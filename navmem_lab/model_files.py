"""navmem_lab.model_files: every file navmem keeps a model in, and how it is written safely.

One module for the formats: the Processing Image Module (save_pim, load_pim), a behaviour learning
alone (save_learner, load_learner, and train_with_checkpoint, which resumes an interrupted run from
its file), and the trained robot (save_robot, load_robot, bundled_robot). Every file is one .npz
with a 'format' and a 'version' entry and no pickle; read_model_file turns every way a file can be
wrong into one NavmemError naming it. atomic_write writes any file through a temporary sibling and a
rename, so that a failure leaves the old file whole.

Uses from navmem.py: one_line (0), the map's parser, load_map and bundled_dir (1. Map), World,
RobotSettings and the actions (2), CameraSettings (3), the Processing Image Module's classes, its
settings (4), LearningSettings (5), the behaviour registry and its declarations (7),
BehaviourLearner, BehaviourSettings, Activation, scenarios, GroundTruthPerception, PIMPerception and
train_behaviour (8. Coordinator); from the lab: train_pim and TrainedPIM (training).
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from navmem import (
    ACTION_NAMES,
    ACTIONS,
    Activation,
    BehaviourLearner,
    BehaviourRegistry,
    BehaviourSettings,
    CameraSettings,
    GroundTruthPerception,
    KohonenVQ,
    LearningSettings,
    LVQNetwork,
    Map,
    MapSettings,
    NavmemError,
    PIMPerception,
    RegionClassifier,
    RegionSettings,
    RobotSettings,
    StereoCameras,
    ViewClassifier,
    ViewSettings,
    World,
    __version__,
    behaviour_declaration,
    behaviour_registry,
    bundled_dir,
    load_map,
    one_line,
    parse_map,
    scenarios,
    train_behaviour,
)
from navmem_lab.training import PIMDataSettings, TrainedPIM, check_trained, train_pim

# =============================================================================
# Writing a file safely
# =============================================================================

def check_writable(path) -> Path:
    """Refuse a file name that is a folder, or whose folder does not exist (before any work)."""
    path = Path(path)
    if path.is_dir():
        raise NavmemError(f"{path} is a folder: give a file name to write")
    if not path.parent.is_dir():
        raise NavmemError(f"cannot write {path}: the folder {path.parent} does not exist")
    return path


def atomic_write(path: Path, write) -> None:
    """Write a file through a temporary sibling and a rename: a failure leaves the old file whole.

    ``write(f)`` fills the temporary file, which is flushed to the disk before it replaces
    ``path`` in one rename. A process killed half-way leaves ``path`` as it was and, beside it,
    a hidden ``.NAME.tmpPID`` that nothing takes for a model (it does not end in .npz).
    """
    path = check_writable(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())       # the bytes are on the disk before the name points at them
        os.replace(tmp, path)
    except OSError as err:
        raise NavmemError(f"cannot write {path}: {err.strerror or err}") from None
    finally:
        if tmp.exists():
            tmp.unlink()


# =============================================================================
# The model files: format, version, and one reader for them all
# =============================================================================

PIM_FORMAT = "navmem-pim"
"""The 'format' entry of a Processing Image Module file."""
PIM_VERSION = 3
"""The newest file format version this navmem reads and the one it writes. Versions 1 and 2 had a
Region Classifier of region labels: they are refused (version 3 tells the class of region)."""


LEARNER_FORMAT = "navmem-behaviour"
"""The 'format' entry of a file of a behaviour learning alone (its table, model, generator, history)."""
LEARNER_VERSION = 1   #: The newest version of a behaviour's file this navmem reads, and the one it writes.
ROBOT_FORMAT = "navmem-robot"
"""The 'format' entry of a trained robot's file: every behaviour's Q-table, and what they were learned with."""
ROBOT_VERSION = 2
"""Version 2 keeps the whole image module, its Region Classifier as it was learned (e.g. on the robot's
own trajectories) and the confusion its observation model comes from; version 1 kept the recipe of
an image module learned on entry views, which load_robot trains again."""


MODEL_FORMATS = {PIM_FORMAT: ("Processing Image Module", "load_pim (or `navmem pim eval`)"),
                 ROBOT_FORMAT: ("trained robot", "navmem_lab.load_robot (or `navmem demo --robot`)"),
                 LEARNER_FORMAT: ("behaviour's learned table", "load_learner")}
"""The 'format' of each kind of navmem model file -> (what it holds, the function that reads it)."""


def refuse_other_kind(path, fmt: str) -> Path:
    """Refuse to write a model of kind ``fmt`` over a file that holds anything else (before any work).

    Only an empty file, or a navmem model file of the same kind, may be replaced: a robot saved
    over an image module, or over a file that is no navmem model at all, would lose it.
    """
    path = check_writable(path)
    if not path.exists() or path.stat().st_size == 0:
        return path
    found = None
    try:
        npz = np.load(path, allow_pickle=False)
        if isinstance(npz, np.lib.npyio.NpzFile):
            with npz:
                found = str(npz["format"]) if "format" in npz.files and npz["format"].shape == () else None
    except Exception:                       # not an .npz at all (text, pickle, a damaged file): not ours
        found = None
    if found == fmt:
        return path
    what = MODEL_FORMATS.get(found, (None,))[0]
    held = f"a navmem {what} file" if what else "not a navmem model file"
    raise NavmemError(f"{path}: is {held}; refusing to write a {MODEL_FORMATS[fmt][0]} over it "
                      "(remove it first, or give another name)")


def map_text(map: Map) -> str:
    """A map's text, rebuilt from the compiled map: layout, labels and palettes blocks."""
    labels = [["."] * map.cols for _ in range(map.rows)]
    for reg in map.regions:
        labels[reg.row][reg.col] = reg.label
    return ("layout:\n" + map.text() + "\nlabels:\n" + "\n".join(" ".join(row) for row in labels)
            + "\npalettes:\n" + "\n".join(f"{reg.label} {reg.palette}" for reg in map.regions) + "\n")


def _map_meta(map: Map) -> dict:
    """What a model file keeps of its map: name, text (map_text) and settings; _map_of rebuilds it."""
    return {"map_name": map.name, "map_text": map_text(map), "map_settings": dataclasses.asdict(map.settings)}


def _map_of(meta: dict) -> Map:
    """The map a model file's meta holds (_map_meta's entries)."""
    return parse_map(meta["map_text"], name=meta["map_name"], settings=MapSettings(**meta["map_settings"]))


def _view_settings(fields: dict) -> ViewSettings:
    """ViewSettings from a file's JSON fields (its rows come back as a list)."""
    return ViewSettings(**{**fields, "rows": tuple(fields["rows"])})


def _write_npz(f, arrays: dict) -> None:
    """np.savez_compressed with no pickle and no clock: the same arrays give the same bytes.

    Older numpy (the 1.x that setup.cfg still allows) stamps every member of the zip with the time
    of writing, so two saves of one model would differ; here every member is dated 1980-01-01 (the
    zip format's first day), and an array that would need pickle is refused. Every model file is
    written by it.
    """
    import zipfile
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, value in arrays.items():
            member = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            member.compress_type = zipfile.ZIP_DEFLATED
            with z.open(member, "w", force_zip64=True) as out:
                np.lib.format.write_array(out, np.asanyarray(value), allow_pickle=False)


def read_model_file(path, fmt: str, newest: int, title: str, origin: str, build):
    """Read a navmem .npz model file (no pickle): check its 'format' and 'version', then build(arrays).

    Every way the file can be wrong becomes one NavmemError naming the file: missing, a folder,
    empty, truncated, corrupt (any byte flipped: the zip's checksums catch it), foreign, pickled,
    of another navmem kind, from a newer navmem, or with parts missing or misshapen.
    """
    path = Path(path)
    if path.is_dir():
        raise NavmemError(f"{path}: is a folder, not a {title} file ({origin})")
    if not path.is_file():
        raise NavmemError(f"{path}: " + ("no such file" if not path.exists() else "not a regular file")
                          + f" (a {title}, {origin})")
    if path.stat().st_size == 0:
        raise NavmemError(f"{path}: is empty, not a {title} (an interrupted copy?)")
    try:
        npz = np.load(path, allow_pickle=False)
        if not isinstance(npz, np.lib.npyio.NpzFile):
            raise NavmemError(f"{path}: a single .npy array, not a {title} (.npz)")
        with npz:
            arrays = {k: npz[k] for k in npz.files}       # read it all now: a damaged member fails here
    except NavmemError:
        raise
    except Exception as err:    # zlib.error, BadZipFile, a SyntaxError or a giant shape in a damaged header...
        raise NavmemError(f"{path}: cannot be read as an .npz file; it may be truncated or corrupt "
                          f"({type(err).__name__}: {one_line(err)})") from None
    found, version = arrays.get("format"), arrays.get("version")
    if found is None or found.shape != () or str(found) != fmt:
        other = MODEL_FORMATS.get(str(found)) if found is not None and found.shape == () else None
        if other is not None:
            raise NavmemError(f"{path}: is a navmem {other[0]} file, not a {title}; read it with {other[1]}")
        raise NavmemError(f"{path}: not a navmem {title} (no 'format' = {fmt!r}; "
                          f"it holds " + (", ".join(sorted(arrays)[:12]) or "nothing")
                          + (", ..." if len(arrays) > 12 else "") + ")")
    if version is None or version.shape != () or not np.issubdtype(version.dtype, np.integer) or version < 1:
        raise NavmemError(f"{path}: has no valid integer 'version'")
    if int(version) > newest:
        raise NavmemError(f"{path}: written by a newer navmem (file format version {int(version)}); this "
                          f"navmem {__version__} reads up to version {newest}: upgrade navmem")
    try:
        return build(arrays)
    except (KeyError, ValueError, TypeError, IndexError, AttributeError, OverflowError) as err:
        problem = f"lacks {err}" if isinstance(err, KeyError) else f"is inconsistent ({one_line(err)})"
        raise NavmemError(f"{path}: a {fmt} file that {problem}") from None  # e.g. a part is missing


# =============================================================================
# The Processing Image Module
# =============================================================================

def save_pim(path, pim: TrainedPIM) -> Path:
    """Write a whole Processing Image Module to one versioned .npz file (no pickle), atomically:
    a save that fails leaves any old file at ``path`` as it was. Returns the path."""
    pim, path = check_trained(pim, "save_pim"), Path(path)
    arrays = {"format": np.array(PIM_FORMAT), "version": np.array(PIM_VERSION),
              "meta": np.array(json.dumps(_pim_meta(pim))), **_pim_arrays(pim)}
    atomic_write(refuse_other_kind(path, PIM_FORMAT), lambda f: _write_npz(f, arrays))
    return path


def _pim_meta(pim: TrainedPIM) -> dict:
    return {**_map_meta(pim.map), "camera": dataclasses.asdict(pim.cameras.settings),
            "data": dataclasses.asdict(pim.data), "region": dataclasses.asdict(pim.region.settings),
            "view": dataclasses.asdict(pim.view.settings),
            "seed": pim.seed, "timings": pim.timings, "navmem": __version__}


def _pim_arrays(pim: TrainedPIM) -> dict:
    """The arrays of a whole image module: its three layers' networks, its View Classifier, its baseline."""
    arrays = {}
    nets = {"layer1": pim.region.layer1, "layer2": [pim.region.layer2], "layer3": [pim.region.layer3]}
    for name, group in nets.items():
        for key in ("codebook", "labels", "mean", "scale"):
            arrays[f"{name}_{key}"] = np.stack([getattr(net, key) for net in group])
        arrays[f"{name}_cols"] = np.array(group[0].cols)
    vq = pim.view.vq
    arrays.update(view_codebook=vq.codebook, view_mean=vq.mean, view_scale=vq.scale, view_counts=vq.counts,
                  baseline_images=pim.baseline[0], baseline_region=pim.baseline[1])
    return arrays


def _pim_from_arrays(a: dict) -> TrainedPIM:
    if int(a["version"]) < 3:
        raise NavmemError(f"a Processing Image Module file of version {int(a['version'])}: its Region Classifier "
                          "tells region labels, which alike regions cannot show; train it again (train_pim or "
                          "`navmem pim train`) to learn the class of region")
    return _pim_from(a, json.loads(str(a["meta"])))


def _pim_from(a: dict, meta: dict, confusion=None) -> TrainedPIM:
    """The image module of a file's arrays (_pim_arrays) and its meta (_pim_meta)."""
    m = _map_of(meta)
    camera, data = CameraSettings(**meta["camera"]), PIMDataSettings(**meta["data"])
    rs, vs = RegionSettings(**meta["region"]), _view_settings(meta["view"])
    nets = {}
    for name in ("layer1", "layer2", "layer3"):
        book, labels, mean, scale = (a[f"{name}_{k}"] for k in ("codebook", "labels", "mean", "scale"))
        cols = int(a[f"{name}_cols"])
        if (book.ndim != 3 or labels.shape != book.shape[:2] or mean.shape != (len(book), book.shape[2])
                or scale.shape != mean.shape or cols < 1 or book.shape[1] % cols):
            raise ValueError(f"{name} arrays of shapes {book.shape}, {labels.shape}, {mean.shape}, {scale.shape} "
                             f"do not fit together")
        nets[name] = [LVQNetwork(*parts, cols) for parts in zip(book, labels, mean, scale)]
    n1 = nets["layer1"][0]
    want2 = 6 * (2 if rs.layer2_input == "coords" else n1.grid[0])
    if len(nets["layer1"]) != 6 or nets["layer2"][0].codebook.shape[1] != want2 \
            or nets["layer3"][0].codebook.shape[1] != 2 or n1.codebook.shape[1] != camera.reduced ** 2:
        raise ValueError("the three layers' sizes do not fit one another")
    vq = KohonenVQ(a["view_codebook"], a["view_mean"], a["view_scale"], a["view_counts"])
    if vq.codebook.shape != (vs.n_classes, vs.n_bands):
        raise ValueError(f"view codebook of shape {vq.codebook.shape}, not ({vs.n_classes}, {vs.n_bands})")
    images, region = a["baseline_images"], a["baseline_region"]
    if images.shape[1:] != (2, camera.reduced, camera.reduced, 3) or region.shape != images.shape[:1]:
        raise ValueError(f"baseline views of shape {images.shape} with {region.shape} labels")
    rc = RegionClassifier(nets["layer1"], nets["layer2"][0], nets["layer3"][0], rs)
    return TrainedPIM(m, rc, ViewClassifier(vq, vs), (images, region), data, int(meta["seed"]),
                      camera, meta.get("timings"), confusion)


def load_pim(path) -> TrainedPIM:
    """Read a module written by save_pim.

    A file that is not one (truncated, foreign, from a newer navmem, missing or
    misshapen parts) raises NavmemError naming the file and what is wrong.
    """
    return read_model_file(path, PIM_FORMAT, PIM_VERSION, "Processing Image Module",
                            "from `navmem pim train`", _pim_from_arrays)


# =============================================================================
# A behaviour learning alone
# =============================================================================

def save_learner(path, learner: BehaviourLearner) -> Path:
    """Write a BehaviourLearner to one versioned .npz (no pickle), atomically: its Q-table, Dyna
    model, random generator state, iteration count and history, all that resuming needs."""
    model = [((s0, a), o) for (s0, a), seen in learner.model.outcomes.items() for o in seen]  # every outcome kept
    hist = learner.history
    meta = {"behaviour": learner.behaviour.name, "rewards": learner.behaviour.rewards,
            "timeout": learner.behaviour.timeout, "actions": list(learner.behaviour.actions),
            "seed": int(learner.seed) if isinstance(learner.seed, (int, np.integer)) else None,
            **_map_meta(learner.world.map),
            "learning": dataclasses.asdict(learner.learning), "settings": dataclasses.asdict(learner.settings),
            "rng": learner.rng.bit_generator.state, "iterations": learner.iterations,
            "n_views": int(learner.perceive.n_views),
            "ground_truth": bool(getattr(learner.perceive, "ground_truth", False)), "navmem": __version__,
            "kept": None if learner.kept is None else {k: learner.kept[k] for k in ("score", "iterations")},
            "keep_best": learner.keep_best, "phase_end": learner.phase_end}
    arrays = {
        "format": np.array(LEARNER_FORMAT), "version": np.array(LEARNER_VERSION), "meta": np.array(json.dumps(meta)),
        "q": learner.q if learner.live_q is None else learner.live_q,
        "kept_q": learner.q[:0] if learner.kept is None else learner.kept["q"],
        "visits": learner.visits,
        "model_key": np.array([(*s0, a) for (s0, a), _ in model], dtype=np.int64).reshape(-1, 4),
        "model_reward": np.array([o[0] for _, o in model], dtype=float),
        "model_next": np.array([o[1] for _, o in model], dtype=np.int64).reshape(-1, 3),
        "model_terminal": np.array([o[2] for _, o in model], dtype=bool),
    }
    for field_ in Activation._fields:
        values = [getattr(a, field_) for a in hist]
        arrays["history_" + field_] = (np.array(["" if v is None else v for v in values], dtype=str)
                                       if field_ in ("behaviour", "region", "entry", "exit", "outcome")
                                       else np.array(values, dtype=float if field_ == "reward" else np.int64))
    atomic_write(refuse_other_kind(path, LEARNER_FORMAT), lambda f: _write_npz(f, arrays))
    return Path(path)


def load_learner(path, perceive=None, registry: BehaviourRegistry | None = None) -> BehaviourLearner:
    """Read a BehaviourLearner written by save_learner, ready to learn on (bit for bit as if never
    stopped) or to test. ``perceive`` must give the same number of classes of view as when it was saved."""
    registry = registry or behaviour_registry()

    def build(a):
        meta = json.loads(str(a["meta"]))
        m = _map_of(meta)
        b = registry[meta["behaviour"]]
        if (b.rewards != meta["rewards"] or b.timeout != meta["timeout"]
                or list(b.actions) != meta.get("actions", list(ACTION_NAMES))):
            raise ValueError(f"behaviour {b.name!r} has changed its rewards, time-out or actions since the "
                             "file was written")
        seeing = perceive or GroundTruthPerception()
        if seeing.n_views != meta["n_views"]:
            how = ("the ground-truth view (GroundTruthPerception): give no perceive" if meta.get("ground_truth")
                   else "an image module's View Classifier: give the perception it learned through, "
                   "perceive=PIMPerception(load_pim(FILE)) with the module of the same run (a `navmem "
                   "reproduce` folder's pim.npz)")
            given = (f"the perception given has {seeing.n_views}" if perceive is not None else
                     f"none was given (the ground truth's has {seeing.n_views})")
            raise ValueError(f"it was learned with {meta['n_views']} classes of view, {how}; {given}")
        learner = BehaviourLearner(m, b, seeing, LearningSettings(**meta["learning"]),
                                   BehaviourSettings(**meta["settings"]), seed=0)
        learner.seed = meta.get("seed")
        if a["q"].shape != learner.q.shape:
            raise ValueError(f"its Q-table is {a['q'].shape}, behaviour {b.name!r} needs {learner.q.shape}")
        learner.q = a["q"].astype(float)
        if meta.get("kept") is not None:
            if a["kept_q"].shape != learner.q.shape:
                raise ValueError(f"its kept Q-table is {a['kept_q'].shape}, not {learner.q.shape}")
            learner.kept = dict(meta["kept"], q=a["kept_q"].astype(float))
            learner.act_by_kept()
        learner.keep_best = int(meta.get("keep_best", 0))
        learner.rng.bit_generator.state = meta["rng"]
        learner.iterations = int(meta["iterations"])
        learner.phase_end = meta.get("phase_end", 0)
        if "visits" in a:
            if a["visits"].shape != learner.q.shape:
                raise ValueError(f"its visit counts are {a['visits'].shape}, not {learner.q.shape}")
            learner.visits = a["visits"].astype(np.int64)
        for key, r, nxt, term in zip(a["model_key"], a["model_reward"], a["model_next"], a["model_terminal"]):
            learner.model.learn(tuple(int(v) for v in key[:3]), int(key[3]), float(r), tuple(int(v) for v in nxt),
                                bool(term))
        columns = [a["history_" + f] for f in Activation._fields]
        learner.history = [Activation(str(b_), str(reg), str(en), str(ex) or None, int(st), float(rw), int(c), str(o))
                           for b_, reg, en, ex, st, rw, c, o in zip(*columns)]
        return learner
    return read_model_file(path, LEARNER_FORMAT, LEARNER_VERSION, "behaviour's learned table",
                            "from save_learner or `navmem reproduce`", build)


def train_with_checkpoint(map, behaviour, iterations: int = 10_000, checkpoint=None, perceive=None, seed=0,
                          every: int = 1000, learning: LearningSettings | None = None,
                          settings: BehaviourSettings | None = None, progress=None,
                          keep_best: int = 0) -> BehaviourLearner:
    """train_behaviour, saving the learner to ``checkpoint`` after every ``every`` decisions.

    If the checkpoint file exists, training resumes from it: an interrupted run
    (Ctrl-C, or a process killed at any moment: the checkpoint is written
    atomically), run again, ends with the same table, Dyna model, generator
    state and history, bit for bit, as one never interrupted. The checkpoint
    must come from a run of the same behaviour, map, settings and seed.
    Without a checkpoint this is train_behaviour.
    """
    behaviour = behaviour_registry()[behaviour] if isinstance(behaviour, str) else behaviour
    if checkpoint is None:
        return train_behaviour(map, behaviour, iterations, perceive, seed, every, learning, settings, progress,
                               keep_best)
    if not Path(checkpoint).parent.is_dir():      # say so before the learning
        raise NavmemError(f"cannot write the checkpoint {checkpoint}: the folder {Path(checkpoint).parent} "
                          "does not exist")
    learner = None
    if Path(checkpoint).exists():
        registry = BehaviourRegistry()                         # the one registry, and the behaviour being
        registry.behaviours = {**behaviour_registry().behaviours, behaviour.name: behaviour}   # trained
        try:
            learner = load_learner(checkpoint, perceive, registry)
        except NavmemError as err:
            raise NavmemError(f"{err}; delete the checkpoint to learn from the start") from None
        asked = {"behaviour": behaviour.name, "map": map.name if isinstance(map, Map) else Path(str(map)).stem,
                 "learning": learning or LearningSettings(), "settings": settings or BehaviourSettings(),
                 "seed": seed, "keep_best": keep_best}
        found = {"behaviour": learner.behaviour.name, "map": learner.world.map.name,
                 "learning": learner.learning, "settings": learner.settings,
                 "seed": seed if learner.seed is None else learner.seed,       # files before the seed was kept
                 "keep_best": learner.keep_best}
        for key in asked:
            if asked[key] != found[key]:
                raise NavmemError(f"{checkpoint}: holds a run with {key} {found[key]!r}, not {asked[key]!r}; "
                                  "resume with the same settings or use another checkpoint")
    return train_behaviour(map, behaviour, iterations, perceive, seed, every, learning, settings, progress,
                           keep_best, learner=learner, after_block=lambda done: save_learner(checkpoint, done))


# =============================================================================
# The trained robot
# =============================================================================

def _render_check(m: Map, camera: CameraSettings) -> np.ndarray:
    """The 10x10 stereo pairs at the first three regions' centres, (3, 2, n, n, 3) uint8: a change of the
    renderer or of the reduction changes them, and a version-2 robot's image module would read them wrong."""
    cams = StereoCameras(m, camera)
    views = [cams.render((*r.centre, 0.5)) for r in m.regions[:3]]
    return np.array([[cams.reduce(v.left), cams.reduce(v.right)] for v in views], np.uint8)


def _physics_check(m: Map) -> list:
    """The pose after a fixed drive from the first region's centre: a change of the physics changes it."""
    world = World(m, pose=(*m.regions[0].centre, 0.0))
    for k in range(240):
        world.step(k // 20 % len(ACTIONS))
    return [round(v, 9) for v in world.pose]


REGION_SOURCES = ("entry views", "trajectories")
"""What a robot's Region Classifier learned from: train_pim's views on entering, or the squared-up
looks along the robot's own trajectories (with_trajectory_classifier)."""


def save_robot(path, pim: TrainedPIM, learners: dict, region_from: str = "entry views") -> Path:
    """Write a trained robot (as train_robot returns it) to one versioned .npz, atomically: the
    behaviours' Q-tables and settings, and what they depend on, so that load_robot can tell a file
    that the code has outgrown; the whole image module (its arrays, as save_pim writes them, but for
    its 1-NN baseline's training views: a pim file keeps those) and the confusion of its classes of
    region that the coordinator's observation model comes from
    (pim.confusion, measured now on validation entry views if it has none). ``region_from`` says
    what its Region Classifier learned from ("entry views", or "trajectories": with_trajectory_classifier)."""
    pim = check_trained(pim, "save_robot")
    if region_from not in REGION_SOURCES:
        raise NavmemError(f"save_robot: region_from = {region_from!r} is not one of " + ", ".join(REGION_SOURCES))
    m = pim.map
    meta = {**_map_meta(m), "camera": dataclasses.asdict(pim.cameras.settings),
            "robot": dataclasses.asdict(RobotSettings()),
            "actions": ACTIONS, "physics": _physics_check(m), "pim_seed": pim.seed,
            "pim_data": dataclasses.asdict(pim.data), "pim_region": dataclasses.asdict(pim.region.settings),
            "pim_view": dataclasses.asdict(pim.view.settings), "navmem": __version__,
            "pim": _pim_meta(pim), "region_from": region_from,
            "behaviours": {name: {"declared": behaviour_declaration(lr.behaviour)[0], "iterations": lr.iterations,
                                  "learning": dataclasses.asdict(lr.learning),
                                  "settings": dataclasses.asdict(lr.settings)}
                           for name, lr in sorted(learners.items())}}
    arrays = {"format": np.array(ROBOT_FORMAT), "version": np.array(ROBOT_VERSION), "meta": np.array(json.dumps(meta)),
              **_pim_arrays(pim), "region_confusion": np.asarray(pim.region_confusion(), np.int64),
              "baseline_images": pim.baseline[0][:0], "baseline_region": pim.baseline[1][:0],   # megabytes: not kept
              "render_check": _render_check(m, pim.cameras.settings)}
    arrays.update({f"q_{name}": lr.q for name, lr in learners.items()})
    atomic_write(refuse_other_kind(path, ROBOT_FORMAT), lambda f: _write_npz(f, arrays))
    return Path(path)


def _same_view_classes(vq: KohonenVQ, codebook, mean, scale, rtol: float = 1e-3) -> bool:
    """Whether a View Classifier trained again gives the classes of view of a saved one: its codebook,
    mean and scale within ``rtol`` of the saved ones (relative to each array's largest value), and
    every saved prototype nearest to its own unit of today's codebook, in today's scaled space."""
    now = (vq.codebook, vq.mean, vq.scale)
    if any(a.shape != np.shape(b) for a, b in zip(now, (codebook, mean, scale))):
        return False
    if any(np.max(np.abs(a - b)) > rtol * np.max(np.abs(b)) for a, b in zip(now, (codebook, mean, scale))):
        return False
    back = (np.asarray(codebook) * scale + mean - vq.mean) / vq.scale        # the saved units in today's space
    nearest = np.argmin(((back[:, None, :] - vq.codebook[None]) ** 2).sum(axis=2), axis=1)
    return bool((nearest == np.arange(len(vq.codebook))).all())


def load_robot(path, map=None, progress=None) -> tuple:
    """Read a robot written by save_robot: its image module (a version-1 file's is trained again, as
    recorded) and its behaviours. Returns (pim, {name: BehaviourLearner}); pim.confusion is the
    confusion its coordinator's observation model comes from.

    A file that no longer fits the code (cameras, actions, physics, behaviours, or an image module
    that now learns other classes of view: _same_view_classes), or was made for another map than
    ``map`` (a Map or a name), raises NavmemError saying what changed. The View Classifier is the
    saved one, to the bit, which the tables learned with.
    """
    def build(a):
        meta = json.loads(str(a["meta"]))
        m = _map_of(meta)
        if map is not None:
            want = map if isinstance(map, Map) else load_map(map)
            if map_text(want) != meta["map_text"] or want.settings != m.settings:
                return m, meta, a, [f"map (it was made for map {meta['map_name']!r}, not {want.name!r})"], None
        changed = [what for what, now, then in (
            ("camera settings", dataclasses.asdict(CameraSettings()), meta["camera"]),
            ("robot settings", dataclasses.asdict(RobotSettings()), meta["robot"]),
            ("actions", {k: list(v) for k, v in ACTIONS.items()}, meta["actions"]),
            ("physics", _physics_check(m), meta["physics"])) if now != then]
        registry = behaviour_registry()
        applying = {b.name for b in registry if scenarios(m, b)}
        if applying != set(meta["behaviours"]):
            changed.append("set of behaviours")
        for name in sorted(applying & set(meta["behaviours"])):
            declared = json.loads(json.dumps(behaviour_declaration(registry[name])[0]))       # tuples as lists
            if declared != meta["behaviours"][name]["declared"]:
                changed.append(f"behaviour {name}")
        # version 2 keeps its whole image module; version 1 its recipe (trained again below)
        if int(a["version"]) >= 2 and not changed:
            seen = _render_check(m, CameraSettings(**meta["camera"])).astype(int)
            if seen.shape != a["render_check"].shape or np.abs(seen - a["render_check"]).max() > 1:
                changed.append("renderer (its image module would read today's images wrong)")
        pim = _pim_from(a, meta["pim"], a["region_confusion"]) if int(a["version"]) >= 2 and not changed else None
        return m, meta, a, changed, pim

    m, meta, arrays, changed, pim = read_model_file(path, ROBOT_FORMAT, ROBOT_VERSION, "trained robot",
                                                "from save_robot or `navmem demo --save-robot`", build)
    if changed:
        raise NavmemError(f"{path}: this robot is stale: the {', '.join(changed)} changed since it was made")
    try:
        data, region = PIMDataSettings(**meta["pim_data"]), RegionSettings(**meta["pim_region"])
        view = _view_settings(meta["pim_view"])
        settings = {name: (LearningSettings(**b["learning"]), BehaviourSettings(**b["settings"]))
                    for name, b in meta["behaviours"].items()}
    except TypeError as err:
        raise NavmemError(f"{path}: this robot is stale: its settings no longer fit ({err})") from None
    if pim is None:
        pim = train_pim(m, meta["pim_seed"], data, region, view, progress=progress)
        vq, saved = pim.view.vq, [arrays[k] for k in ("view_codebook", "view_mean", "view_scale")]
        if not _same_view_classes(vq, *saved):
            raise NavmemError(f"{path}: this robot is stale: the image module trained today gives other classes "
                              "of view")
        # Its tables learned with the saved classes of view: use them to the bit (another machine's floating
        # point moves the View Classifier trained again by about 1e-6).
        pim.view.vq = KohonenVQ(*saved, counts=vq.counts)
    perceive = PIMPerception(pim, region="truth", view="truth")
    registry = behaviour_registry()
    learners = {}
    for name, (learning, behaviour_settings) in settings.items():
        learner = BehaviourLearner(m, registry[name], perceive, learning, behaviour_settings, seed=0)
        q = arrays.get(f"q_{name}")
        if q is None or q.shape != learner.q.shape:
            raise NavmemError(f"{path}: this robot is stale: behaviour {name} needs a table of {learner.q.shape}")
        learner.q = q.astype(float)
        learner.iterations = int(meta["behaviours"][name]["iterations"])
        learners[name] = learner
    return pim, learners


def bundled_robot(map_name: str = "paper") -> Path | None:
    """The trained robot navmem ships for a bundled map (models/MAP-robot.npz), or None."""
    try:
        path = bundled_dir("navmem_models", "models") / f"{map_name}-robot.npz"
    except NavmemError:
        return None
    return path if path.is_file() else None
