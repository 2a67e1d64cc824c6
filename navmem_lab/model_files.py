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

import contextlib
import dataclasses
import json
import math
import os
import zipfile
from collections.abc import Callable
from glob import escape as glob_escape
from pathlib import Path
from typing import NamedTuple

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
    classes_of_region,
    load_map,
    new_q_table,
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


def _running(pid: int) -> bool:
    """Is process ``pid`` alive (on this machine)?"""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError, OverflowError):
        return True                     # someone else's, or no way to tell: leave its file alone
    return True


def remove_stale_temporaries(path: Path) -> list:
    """Remove the temporaries ``.NAME.tmpPID`` that saves of ``path`` killed half-way left beside it
    (those of processes no longer running, or of this one); returns their names."""
    gone = []
    for tmp in path.parent.glob(f".{glob_escape(path.name)}.tmp*"):
        pid = tmp.name[len(path.name) + 5:]
        if pid.isdigit() and (int(pid) == os.getpid() or not _running(int(pid))):
            with contextlib.suppress(OSError):
                tmp.unlink()
                gone.append(tmp.name)
    return gone


def atomic_write(path: Path, write) -> None:
    """Write a file through a temporary sibling and a rename: a failure leaves the old file whole.

    ``write(f)`` fills the temporary file, which is flushed to the disk before it replaces
    ``path`` in one rename. A process killed half-way leaves ``path`` as it was and, beside it,
    a hidden ``.NAME.tmpPID`` that nothing takes for a model (it does not end in .npz), which the
    next save of ``path`` removes (remove_stale_temporaries).
    """
    path = check_writable(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    remove_stale_temporaries(path)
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
    """The map a model file's meta holds (_map_meta's entries, checked by check_fields)."""
    try:
        return parse_map(meta["map_text"], name=meta["map_name"], settings=meta["map_settings"])
    except NavmemError as err:
        raise NavmemError(f"meta field 'map_text' is no good map ({one_line(err)})") from None


def _view_settings(fields: dict) -> ViewSettings:
    """ViewSettings from a file's JSON fields (its rows come back as a list)."""
    rows = fields.get("rows")
    return ViewSettings(**{**fields, "rows": tuple(rows)} if isinstance(rows, list) else fields)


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


# -- What a model file must hold: one table of its meta fields and one of its arrays a kind -------------
# read_model_file checks every file against its kind's tables before anything is built from it, so
# that a file that loads works. A field the tables do not name is ignored (a newer navmem's extra
# field is no error); to check a new one, add a line to its kind's table, as the robot's
#     "region_from": Want(lambda v: v in REGION_SOURCES, "...", optional=True),
# (optional: the files written before it lack it).
# A field named by a settings class is checked by building that class.

MAX_MEMBER_BYTES = 48_000_000
"""The most any one part (zip member) of an honest model file holds, inflated [bytes]: a Processing
Image Module's entry views of 26 times the paper's places; larger parts are refused unread."""
MAX_META_DEPTH = 8
"""The deepest nesting of lists and dicts a model file's meta holds (a robot's is 4 deep)."""
MAX_NUMBER = 1e12
"""The largest size of any number a model file keeps (a Q-value, a reward, a codebook's unit):
far beyond an honest one, and far from overflowing when summed."""


class Want(NamedTuple):
    """What a meta field must be: ``test(value)`` says whether it is, ``expected`` says so in words."""

    test: Callable
    expected: str
    optional: bool = False
    """May the field be missing (files written before it was kept)?"""


def _is(*types, test=lambda v: True):
    """A test: the value is of one of ``types`` (a bool is no number) and passes ``test``."""
    return lambda v: (isinstance(v, types) and not (isinstance(v, bool) and bool not in types)
                      and bool(test(v)))


def _integer(low=0, high=2 ** 63 - 1, optional=False, none=False) -> Want:
    """An integer in [low, high] (or None if ``none``)."""
    ok = _is(int, test=lambda v: low <= v <= high)
    return Want((lambda v: v is None or ok(v)) if none else ok,
                f"an integer from {low} to {high}" + (" or null" if none else ""), optional)


def _finite(v) -> bool:
    return _is(int, float, test=lambda x: math.isfinite(x) and abs(x) <= MAX_NUMBER)(v)


_TEXT = Want(_is(str, test=lambda v: v != ""), "a text")
_NUMBERS = Want(_is(dict, test=lambda v: all(_is(str)(k) and _finite(x) for k, x in v.items())),
               f"a dict of finite numbers (at most {MAX_NUMBER:g})")
_RNG = Want(_is(dict, test=lambda v: set(v) == {"bit_generator", "state", "has_uint32", "uinteger"}
               and v["bit_generator"] == "PCG64" and _is(dict)(v["state"]) and set(v["state"]) == {"state", "inc"}
               and all(_is(int, test=lambda x: 0 <= x < 2 ** 128)(x) for x in v["state"].values())
               and v["has_uint32"] in (0, 1) and _is(int)(v["has_uint32"])
               and _is(int, test=lambda x: 0 <= x < 2 ** 32)(v["uinteger"])),
           "a PCG64 generator's state (numpy's bit_generator.state)")
_FIELDS = Want(_is(dict), "a dict of settings")
#: The meta fields every model file keeps of its map: field -> what a good value is.
MAP_META = {"map_name": _TEXT, "map_text": _TEXT, "map_settings": MapSettings}
#: The meta fields of an image module's file (and a version-2 robot's 'pim'): field -> what a good value is.
PIM_META = {**MAP_META, "camera": CameraSettings, "data": PIMDataSettings, "region": RegionSettings,
            "view": ViewSettings, "seed": _integer(),
            "timings": Want(lambda v: v is None or _NUMBERS.test(v) and all(x >= 0 for x in v.values()),
                            "null or a dict of seconds", True),
            "navmem": _TEXT}
#: The meta fields of a behaviour learner's file: field -> what a good value is.
LEARNER_META = {**MAP_META, "behaviour": _TEXT, "rewards": _NUMBERS, "timeout": _integer(1, 1_000_000),
                "actions": Want(_is(list, test=lambda v: v and all(a in ACTION_NAMES for a in v)),
                                "a list of action names"),
                "seed": _integer(none=True), "learning": LearningSettings,
                "settings": BehaviourSettings, "rng": _RNG,
                "iterations": _integer(0, 10 ** 12), "n_views": _integer(1, 100_000),
                "ground_truth": Want(_is(bool), "true or false"), "navmem": _TEXT,
                "kept": Want(lambda v: v is None or (_is(dict)(v) and set(v) == {"score", "iterations"}
                                                     and _finite(v["score"]) and _integer(0, 10 ** 12).test(
                                                         v["iterations"])),
                             "null or {score: a finite number, iterations: a count}"),
                "keep_best": _integer(0, 1_000_000), "phase_end": _integer(0, 10 ** 12, none=True)}
#: The meta fields of each behaviour in a trained robot's file: field -> what a good value is.
ROBOT_BEHAVIOUR_META = {"declared": Want(_is(dict), "a behaviour's declaration"), "iterations": _integer(0, 10 ** 12),
                        "learning": LearningSettings, "settings": BehaviourSettings}
ROBOT_META = {**MAP_META, "camera": _FIELDS, "robot": _FIELDS,
              "actions": Want(_is(dict, test=lambda v: all(_is(list)(x) and all(_finite(y) for y in x)
                                                          for x in v.values())),
                              "a dict of actions' wheel speeds"),
              "physics": Want(_is(list, test=lambda v: len(v) == 3 and all(_finite(x) for x in v)),
                              "a pose, 3 finite numbers"),
              "pim_seed": _integer(), "pim_data": PIMDataSettings, "pim_region": RegionSettings,
              "pim_view": ViewSettings,
              "navmem": _TEXT,
              "behaviours": Want(_is(dict, test=lambda v: all(_is(dict)(b) for b in v.values())),
                                 "a dict of behaviours' records"),
              "pim": Want(_is(dict), "the image module's meta (PIM_META: version 2 keeps it)", optional=True),
              "region_from": Want(lambda v: v in REGION_SOURCES, "what its Region Classifier learned from, one "
                                  "of REGION_SOURCES ('entry views', 'trajectories')", optional=True)}
"""The meta fields of each kind of file: name -> a Want, or the settings class its fields make."""


ADDED_LATER = {"PIMDataSettings": ("entry_heading_sd",),
               "LearningSettings": ("planner", "priority_threshold", "step_size_power", "exploration", "random_phase"),
               "BehaviourSettings": ("rewards",)}
"""Settings fields that files written before them lack (the bundled robots): these take their default.
Every other field of a settings class must be in the file."""


def _depth(value) -> int:
    """How deeply lists and dicts nest in a JSON value (without recursion)."""
    deepest, todo = 0, [(value, 0)]
    while todo:
        v, d = todo.pop()
        if isinstance(v, (dict, list)):
            deepest = max(deepest, d + 1)
            if deepest > MAX_META_DEPTH:
                break
            todo.extend((x, d + 1) for x in (v.values() if isinstance(v, dict) else v))
    return deepest


def read_meta(a: dict) -> dict:
    """The JSON meta of a model file's arrays: a dict no deeper than MAX_META_DEPTH."""
    meta = a["meta"]
    if meta.shape != () or meta.dtype.kind != "U":
        raise ValueError(f"its meta is a {meta.dtype} array of shape {meta.shape}, not one text")
    try:
        meta = json.loads(str(meta))
    except RecursionError:
        raise ValueError(f"its meta nests deeper than {MAX_META_DEPTH} levels") from None
    except ValueError as err:
        raise ValueError(f"its meta is not JSON ({one_line(err)})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"its meta is a JSON {type(meta).__name__}, not an object")
    if _depth(meta) > MAX_META_DEPTH:
        raise ValueError(f"its meta nests deeper than {MAX_META_DEPTH} levels")
    return meta


def check_fields(where: str, fields, table: dict) -> dict:
    """Check a dict of fields against its table (key -> Want or settings class); returns the fields with
    every settings class built. NavmemError names ``where`` and the field, and what it must be."""
    if not isinstance(fields, dict):
        raise NavmemError(f"{where} is {type(fields).__name__}, not a dict of fields")
    out = dict(fields)
    for key, want in table.items():
        if key not in fields:
            if isinstance(want, Want) and want.optional:
                continue
            expected = want.expected if isinstance(want, Want) else f"the fields of {want.__name__}"
            raise NavmemError(f"{where} lacks the field {key!r} ({expected})")
        value = fields[key]
        if isinstance(want, Want):
            if not want.test(value):
                raise NavmemError(f"{where}: field {key!r} = {one_line(repr(value))} must be {want.expected}")
            continue
        if not isinstance(value, dict):
            raise NavmemError(f"{where}: field {key!r} must be a dict of {want.__name__}'s fields, not "
                              f"{type(value).__name__}")
        lacking = [f.name for f in dataclasses.fields(want)
                   if f.name not in value and f.name not in ADDED_LATER.get(want.__name__, ())]
        if lacking:                               # no silent default: the file says how it was made
            raise NavmemError(f"{where}: field {key!r} lacks {want.__name__}'s " + ", ".join(lacking))
        try:
            out[key] = _view_settings(value) if want is ViewSettings else want(**value)
        except (TypeError, NavmemError, KeyError) as err:
            raise NavmemError(f"{where}: field {key!r}: {one_line(err)}") from None
    return out


def check_array(a: dict, name: str, kind: str, ndim: int, low=None, high=None) -> np.ndarray:
    """The array ``name`` of a file's arrays, of dtype kind ``kind`` ('f' float, 'i' integer, 'b' bool,
    'U' text, 'u1' bytes) and ``ndim`` dimensions, its values finite and in [low, high]; ValueError
    naming it otherwise (read_model_file adds the file's name)."""
    if name not in a:
        raise KeyError(name)
    x = a[name]
    fits = x.dtype == np.uint8 if kind == "u1" else (x.dtype.kind in ("iu" if kind == "i" else kind))
    if not fits or x.ndim != ndim:
        raise ValueError(f"its array {name!r} is {x.dtype} of {x.ndim} dimensions; it must be "
                         f"{dict(f='float', i='integer', b='bool', U='text', u1='uint8')[kind]} of {ndim}")
    if x.size and kind in "fi":
        if not np.isfinite(x).all():
            raise ValueError(f"its array {name!r} holds NaN or infinite values")
        lo, hi = (MAX_NUMBER * -1 if low is None else low), (MAX_NUMBER if high is None else high)
        if x.min() < lo or x.max() > hi:
            raise ValueError(f"its array {name!r} holds values from {x.min():.6g} to {x.max():.6g}; "
                             f"they must lie from {lo:g} to {hi:g}")
    return x


def _members(path: Path) -> None:
    """Refuse a zip whose parts would inflate past MAX_MEMBER_BYTES, from its directory, before reading any."""
    try:
        with zipfile.ZipFile(path) as z:
            sizes = [(info.filename, info.file_size) for info in z.infolist()]
    except (zipfile.BadZipFile, OSError, ValueError):
        return                                   # not a zip: np.load says what it is
    if len(sizes) > 10_000:
        raise NavmemError(f"{path}: has {len(sizes):,} parts; no honest model file has 10,000: refused unread")
    name, size = max(sizes, key=lambda s: s[1], default=("", 0))
    if size > MAX_MEMBER_BYTES:
        raise NavmemError(f"{path}: its part {name!r} would inflate to {size:,} bytes; no honest model file "
                          f"holds more than {MAX_MEMBER_BYTES:,} bytes in one part: refused unread")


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
    _members(path)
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
    if found is None or found.shape != () or found.dtype.kind != "U" or str(found) != fmt:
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
    except NavmemError as err:
        text = str(err)
        raise NavmemError(text if text.startswith(str(path)) else f"{path}: {text}") from None
    except (KeyError, ValueError, TypeError, IndexError, AttributeError, OverflowError, RecursionError) as err:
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


PIM_ARRAYS = {
    "layer1_codebook": ("f", 3), "layer1_labels": ("i", 2, 0), "layer1_mean": ("f", 2, 0, 255),
    "layer1_scale": ("f", 2, 1e-12), "layer1_cols": ("i", 0, 1, 1000),              # on pixels 0 to 255
    "layer2_codebook": ("f", 3), "layer2_labels": ("i", 2, 0), "layer2_mean": ("f", 2, 0),
    "layer2_scale": ("f", 2, 1e-12), "layer2_cols": ("i", 0, 1, 1000),              # on distances or nodes
    "layer3_codebook": ("f", 3, 0), "layer3_labels": ("i", 2, 0), "layer3_mean": ("f", 2, 0, 0),
    "layer3_scale": ("f", 2, 1, 1), "layer3_cols": ("i", 0, 1, 1000),               # on layer 2's nodes
    "view_codebook": ("f", 2), "view_mean": ("f", 1), "view_scale": ("f", 1, 1e-12), "view_counts": ("i", 1, 0),
    "baseline_images": ("u1", 5), "baseline_region": ("i", 1, 0)}
"""The arrays of a Processing Image Module file: name -> (dtype kind, dimensions, least, most value)."""


def _pim_from_arrays(a: dict) -> TrainedPIM:
    if int(a["version"]) < 3:
        raise NavmemError(f"a Processing Image Module file of version {int(a['version'])}: its Region Classifier "
                          "tells region labels, which alike regions cannot show; train it again (train_pim or "
                          "`navmem pim train`) to learn the class of region")
    return _pim_from(a, read_meta(a))


def _pim_from(a: dict, meta: dict, confusion=None, where: str = "its meta") -> TrainedPIM:
    """The image module of a file's arrays (_pim_arrays) and its meta (_pim_meta), checked against
    PIM_META (``where`` names the meta in errors) and PIM_ARRAYS."""
    meta = check_fields(where, meta, PIM_META)
    for name, want in PIM_ARRAYS.items():
        check_array(a, name, *want)
    m = _map_of(meta)
    camera, data, rs, vs = meta["camera"], meta["data"], meta["region"], meta["view"]
    n_classes = len(classes_of_region(m))
    nets = {}
    for name in ("layer1", "layer2", "layer3"):
        book, labels, mean, scale = (a[f"{name}_{k}"] for k in ("codebook", "labels", "mean", "scale"))
        cols = int(a[f"{name}_cols"])
        if (book.ndim != 3 or 0 in book.shape or labels.shape != book.shape[:2]
                or mean.shape != (len(book), book.shape[2]) or scale.shape != mean.shape or book.shape[1] % cols):
            raise ValueError(f"its arrays {name}_codebook {book.shape}, {name}_labels {labels.shape}, {name}_mean "
                             f"{mean.shape}, {name}_scale {scale.shape} and {name}_cols {cols} do not fit together")
        if labels.max() >= n_classes:
            raise ValueError(f"its array '{name}_labels' names class {labels.max()}; map {m.name!r} has "
                             f"{n_classes} classes of region")
        grid = labels.reshape(len(labels), -1, cols)
        if name != "layer3" and ((grid != grid[:, :, :1]).any() or (np.diff(grid[:, :, 0], axis=1) <= 0).any()):
            raise ValueError(f"its array '{name}_labels' is not one class a row of {name}_cols = {cols} "
                             "prototypes, the classes in rising order")
        nets[name] = [LVQNetwork(*parts, cols) for parts in zip(book, labels, mean, scale)]
    n1 = nets["layer1"][0]
    want2 = 6 * (2 if rs.layer2_input == "coords" else n1.grid[0])
    if len(nets["layer1"]) != 6 or nets["layer2"][0].codebook.shape[1] != want2 \
            or nets["layer3"][0].codebook.shape[1] != 2 or n1.codebook.shape[1] != camera.reduced ** 2 \
            or len(nets["layer2"]) != 1 or len(nets["layer3"]) != 1 \
            or nets["layer3"][0].codebook.shape[0] != nets["layer2"][0].codebook.shape[0] \
            or nets["layer3"][0].cols != nets["layer2"][0].cols:
        raise ValueError("the three layers' arrays do not fit one another: layer1_codebook "
                         f"{a['layer1_codebook'].shape}, layer2_codebook {a['layer2_codebook'].shape}, layer3_codebook "
                         f"{a['layer3_codebook'].shape}, layer1_cols {n1.cols}, layer2_cols {nets['layer2'][0].cols}, "
                         f"layer3_cols {nets['layer3'][0].cols}")
    vq = KohonenVQ(a["view_codebook"], a["view_mean"], a["view_scale"], a["view_counts"])
    if vq.codebook.shape != (vs.n_classes, vs.n_bands) or vq.mean.shape != (vs.n_bands,) \
            or vq.scale.shape != (vs.n_bands,) or vq.counts.shape != (vs.n_classes,):
        raise ValueError(f"its arrays view_codebook {vq.codebook.shape}, view_mean {vq.mean.shape}, view_scale "
                         f"{vq.scale.shape} and view_counts {vq.counts.shape} do not fit its meta's view settings "
                         f"(n_classes {vs.n_classes}, n_bands {vs.n_bands})")
    images, region = a["baseline_images"], a["baseline_region"]
    if images.shape[1:] != (2, camera.reduced, camera.reduced, 3) or region.shape != images.shape[:1]:
        raise ValueError(f"its arrays baseline_images {images.shape} and baseline_region {region.shape} do not fit "
                         f"together or the cameras' reduced images")
    if region.size and region.max() >= n_classes:
        raise ValueError(f"its array 'baseline_region' names class {region.max()}; map {m.name!r} has {n_classes}")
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


LEARNER_ARRAYS = {"q": ("f", 4), "kept_q": ("f", 4), "visits": ("i", 4, 0), "model_key": ("i", 2, 0),
                  "model_reward": ("f", 1), "model_next": ("i", 2, 0), "model_terminal": ("b", 1),
                  "history_steps": ("i", 1, 0, 10 ** 7), "history_reward": ("f", 1),
                  "history_contacts": ("i", 1, 0, 10 ** 7),
                  **{f"history_{f}": ("U", 1) for f in ("behaviour", "region", "entry", "exit", "outcome")}}
"""The arrays of a behaviour's learned table's file: name -> (dtype kind, dimensions, least, most value)."""
OUTCOMES = ("right_region", "wrong_region", "released", "contact", "timeout")
"""Every way an activation can end (Activation.outcome)."""


def load_learner(path, perceive=None, registry: BehaviourRegistry | None = None) -> BehaviourLearner:
    """Read a BehaviourLearner written by save_learner, ready to learn on (bit for bit as if never
    stopped) or to test. ``perceive`` must give the same number of classes of view as when it was saved."""
    registry = registry or behaviour_registry()

    def build(a):
        meta = check_fields("its meta", read_meta(a), LEARNER_META)
        for name, want in LEARNER_ARRAYS.items():
            check_array(a, name, *want)
        m = _map_of(meta)
        if meta["behaviour"] not in registry.behaviours:
            raise NavmemError(f"meta field 'behaviour' = {meta['behaviour']!r} is no behaviour navmem knows; "
                              "known: " + ", ".join(registry.behaviours))
        b = registry[meta["behaviour"]]
        now = {"rewards": b.rewards, "timeout": b.timeout, "actions": list(b.actions)}
        odd = [k for k in now if now[k] != meta.get(k, list(ACTION_NAMES))]
        if odd:
            raise ValueError(f"behaviour {b.name!r} has changed since the file was written: its meta's "
                             + "; ".join(f"{k} {one_line(repr(meta.get(k)))}, now {now[k]!r}" for k in odd))
        seeing = perceive or GroundTruthPerception()
        if seeing.n_views != meta["n_views"]:
            how = ("the ground-truth view (GroundTruthPerception): give no perceive" if meta.get("ground_truth")
                   else "an image module's View Classifier: give the perception it learned through, "
                   "perceive=PIMPerception(load_pim(FILE)) with the module of the same run (a `navmem "
                   "reproduce` folder's pim.npz)")
            given = (f"the perception given has {seeing.n_views}" if perceive is not None else
                     f"none was given (the ground truth's has {seeing.n_views})")
            raise ValueError(f"it was learned with {meta['n_views']} classes of view, {how}; {given}")
        learner = BehaviourLearner(m, b, seeing, meta["learning"], meta["settings"], seed=0)
        learner.seed = meta.get("seed")
        shape = learner.q.shape
        for name in ("q", "visits") + (("kept_q",) if meta.get("kept") is not None else ()):
            if name in a and a[name].shape != shape:
                raise ValueError(f"its array {name!r} is {a[name].shape}, behaviour {b.name!r} needs {shape}")
        learner.q = a["q"].astype(float)
        if meta.get("kept") is not None:
            learner.kept = dict(meta["kept"], q=a["kept_q"].astype(float))
            learner.act_by_kept()
        learner.keep_best = int(meta.get("keep_best", 0))
        try:
            learner.rng.bit_generator.state = meta["rng"]
        except (TypeError, ValueError, KeyError, OverflowError) as err:
            raise ValueError(f"its meta field 'rng' is no PCG64 generator's state ({one_line(err)})") from None
        learner.iterations = int(meta["iterations"])
        learner.phase_end = meta.get("phase_end", 0)
        if learner.phase_end is not None and learner.phase_end > learner.iterations:
            raise ValueError(f"its meta field 'phase_end' = {learner.phase_end} lies past its "
                             f"{learner.iterations} iterations")
        if "visits" in a:
            learner.visits = a["visits"].astype(np.int64)
        keys, nxt = a["model_key"], a["model_next"]
        n = len(keys)
        if keys.shape[1:] != (4,) or nxt.shape != (n, 3) or a["model_reward"].shape != (n,) \
                or a["model_terminal"].shape != (n,):
            raise ValueError(f"its Dyna model's arrays model_key {keys.shape}, model_next {nxt.shape}, model_reward "
                             f"{a['model_reward'].shape} and model_terminal {a['model_terminal'].shape} do not fit "
                             "together")
        for what, cells, top in (("model_key", keys, shape), ("model_next", nxt, shape[:3])):
            if n and (cells >= np.array(top)).any():
                raise ValueError(f"its array {what!r} names a state or action past the Q-table's {shape}")
        for key, r, s1, term in zip(keys, a["model_reward"], nxt, a["model_terminal"]):
            learner.model.learn(tuple(int(v) for v in key[:3]), int(key[3]), float(r), tuple(int(v) for v in s1),
                                bool(term))
        columns = [a["history_" + f] for f in Activation._fields]
        if len({len(c) for c in columns}) > 1:
            raise ValueError("its history arrays are of different lengths: " + ", ".join(
                f"history_{f} {len(c)}" for f, c in zip(Activation._fields, columns)))
        labels, sides = {r.label for r in m.regions}, set("NESW")
        for f, allowed in (("behaviour", {b.name}), ("region", labels), ("entry", sides), ("exit", sides | {""}),
                           ("outcome", set(OUTCOMES))):
            odd = set(a["history_" + f].tolist()) - allowed
            if odd:
                raise ValueError(f"its array 'history_{f}' holds {sorted(odd)[0]!r}, not one of "
                                 + ", ".join(map(repr, sorted(allowed))))
        if int(a["history_steps"].sum()) != learner.iterations:
            raise ValueError(f"its history's steps add up to {int(a['history_steps'].sum())}, not its meta's "
                             f"{learner.iterations} iterations")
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
    renderer or of the reduction changes them, and a version-2 robot's image module would read them wrong.
    Rendered once a process for each map's text and camera settings (a copy each time)."""
    key = (map_text(m), m.settings, camera)
    if key not in _RENDER_CHECKS:
        cams = StereoCameras(m, camera)
        views = [cams.render((*r.centre, 0.5)) for r in m.regions[:3]]
        _RENDER_CHECKS[key] = np.array([[cams.reduce(v.left), cams.reduce(v.right)] for v in views], np.uint8)
    return _RENDER_CHECKS[key].copy()


_PHYSICS_CHECKS, _RENDER_CHECKS = {}, {}


def _physics_check(m: Map) -> list:
    """The pose after a fixed drive from the first region's centre: a change of the physics changes it.
    Driven once a process for each map's text (the physics cannot change while it runs)."""
    key = (map_text(m), m.settings)
    if key not in _PHYSICS_CHECKS:
        world = World(m, pose=(*m.regions[0].centre, 0.0))
        for k in range(240):
            world.step(k // 20 % len(ACTIONS))
        _PHYSICS_CHECKS[key] = [round(v, 9) for v in world.pose]
    return list(_PHYSICS_CHECKS[key])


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


ROBOT_ARRAYS = {"view_codebook": ("f", 2), "view_mean": ("f", 1), "view_scale": ("f", 1, 1e-12), "q": ("f", 4)}
"""The arrays of a trained robot's file (q: every behaviour's q_NAME): name -> (dtype kind, dimensions, ...)."""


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
        meta = check_fields("its meta", read_meta(a), ROBOT_META)
        for name, record in meta["behaviours"].items():
            meta["behaviours"][name] = check_fields(f"its meta's behaviour {name!r}", record, ROBOT_BEHAVIOUR_META)
        for name in ("view_codebook", "view_mean", "view_scale") + tuple(f"q_{b}" for b in meta["behaviours"]):
            check_array(a, name, *ROBOT_ARRAYS[name.split("_")[0] if name.startswith("q_") else name])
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
            saved = meta["behaviours"][name]["declared"]
            odd = sorted(k for k in set(declared) | set(saved) if declared.get(k, None) != saved.get(k, None))
            if odd:
                changed.append(f"behaviour {name} (its declared " + ", ".join(
                    f"{k} = {one_line(repr(saved.get(k, 'missing')))}, now {one_line(repr(declared.get(k)))}"
                    for k in odd[:3]) + ")")
        if int(a["version"]) < 2 or changed:     # version 2 keeps its whole image module; version 1 its recipe
            return m, meta, a, changed, None     # (trained again below)
        if "pim" not in meta:
            raise KeyError("pim")
        seen = _render_check(m, CameraSettings(**meta["camera"])).astype(int)
        if check_array(a, "render_check", "u1", 5).shape != seen.shape or np.abs(seen - a["render_check"]).max() > 1:
            return m, meta, a, ["renderer (its render_check: its image module would read today's images wrong)"], None
        confusion, n = check_array(a, "region_confusion", "i", 2, 0), len(classes_of_region(m))
        if confusion.shape != (n, n):
            raise ValueError(f"its array 'region_confusion' is {confusion.shape}, not ({n}, {n}): the map's "
                             f"{n} classes of region")
        return m, meta, a, changed, _pim_from(a, meta["pim"], confusion, "its meta's 'pim'")

    m, meta, arrays, changed, pim = read_model_file(path, ROBOT_FORMAT, ROBOT_VERSION, "trained robot",
                                                "from save_robot or `navmem demo --save-robot`", build)
    if changed:
        raise NavmemError(f"{path}: this robot is stale: the {', '.join(changed)} changed since it was made")
    data, region, view = meta["pim_data"], meta["pim_region"], meta["pim_view"]
    if pim is not None:
        view = pim.view.settings
    settings = {name: (b["learning"], b["settings"]) for name, b in meta["behaviours"].items()}
    for name, (_, behaviour_settings) in settings.items():          # before the image module's training
        table = new_q_table(behaviour_registry()[name], view.n_classes, behaviour_settings.arcs).shape
        q = arrays.get(f"q_{name}")
        if q is None or q.shape != table:
            raise NavmemError(f"{path}: this robot is stale: behaviour {name} needs a table 'q_{name}' of {table}")
    if pim is None:
        vs = [arrays[k].shape for k in ("view_codebook", "view_mean", "view_scale")]
        if vs != [(view.n_classes, view.n_bands), (view.n_bands,), (view.n_bands,)]:
            raise NavmemError(f"{path}: its View Classifier's arrays view_codebook, view_mean and view_scale are "
                              f"of shapes {vs}, not ({view.n_classes}, {view.n_bands}) and ({view.n_bands},) as "
                              "its meta's 'pim_view' says")
        pim = train_pim(m, meta["pim_seed"], data, region, view, progress=progress)
        vq, saved = pim.view.vq, [arrays[k] for k in ("view_codebook", "view_mean", "view_scale")]
        if not _same_view_classes(vq, *saved):
            raise NavmemError(f"{path}: this robot is stale: the image module trained today gives other classes "
                              "of view than its view_codebook, view_mean and view_scale")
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
