"""Reliability: hostile maps, out-of-range settings, damaged model files, saves and training runs
killed half-way, reproducibility across processes, broken plugins, command-line errors, and the
soak run's own checks. Everything a student can get wrong gets one clear error, never a traceback."""
import contextlib
import dataclasses
import hashlib
import io
import math
import os
import pickle
import random
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import navmem
import navmem_lab
import navmem_lab as lab
from navmem import BehaviourError, MapError, NavmemError

ROOT = Path(navmem.__file__).resolve().parent
ENV = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")      # the worktree's navmem, not an installed one
REGISTRY = navmem.BehaviourRegistry.discover()
TINY_PIM = dict(data=navmem.PIMDataSettings(per_region=4, test_per_region=2),
                region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                view=navmem.ViewSettings(n_classes=4))


@contextlib.contextmanager
def time_limit(seconds):
    """Fail, rather than hang, when the block takes longer than ``seconds`` (SIGALRM: POSIX)."""
    def expire(signum, frame):
        raise TimeoutError(f"still running after {seconds} s: a hang")
    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def wait_for(path, proc, seconds=120):
    """Wait until ``path`` exists (the child's signal), failing if the child dies or takes too long."""
    deadline = time.monotonic() + seconds
    while not Path(path).exists():
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else f"child exited {proc.returncode}"
        assert time.monotonic() < deadline, "the child never got there"
        time.sleep(0.02)


def kill(proc):
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL


# =============================================================================
# Hostile maps: a valid Map, or a MapError with a line and a column; nothing else
# =============================================================================

BUNDLED = [p.read_text(encoding="utf-8") for p in navmem.bundled_maps().values()]
GLYPHS = list(navmem.TILES) + list(navmem.ASCII_TILES) + list(".#:* \t1é") + ["\x00", "\x0b", "\x0c", "\u2028",
                                                                                 "\ufeff", "\U0001F600", "²"]
any_char = st.one_of(st.sampled_from(GLYPHS), st.characters())


def lines_of(draw, text):
    lines = text.split("\n")
    return lines, draw(st.integers(0, len(lines) - 1))


def insert_char(draw, text):
    i = draw(st.integers(0, len(text)))
    return text[:i] + draw(any_char) + text[i:]


def delete_char(draw, text):
    i = draw(st.integers(0, max(0, len(text) - 1)))
    return text[:i] + text[i + 1:]


def replace_char(draw, text):
    i = draw(st.integers(0, max(0, len(text) - 1)))
    return text[:i] + draw(any_char) + text[i + 1:]


def break_join(draw, text):
    """A tile swapped for another tile: its sides no longer meet its neighbours'."""
    spots = [i for i, ch in enumerate(text) if ch in navmem.TILES or ch in navmem.ASCII_TILES]
    if not spots:
        return text
    i = draw(st.sampled_from(spots))
    return text[:i] + draw(st.sampled_from(list(navmem.TILES) + list(navmem.ASCII_TILES) + ["."])) + text[i + 1:]


def ragged_row(draw, text):
    lines, k = lines_of(draw, text)
    cut = draw(st.integers(0, len(lines[k]) + 3))
    lines[k] = lines[k][:cut] if cut <= len(lines[k]) else lines[k] + "-" * (cut - len(lines[k]))
    return "\n".join(lines)


def shuffle_lines(draw, text):
    lines, k = lines_of(draw, text)
    what = draw(st.sampled_from(["delete", "duplicate", "swap"]))
    if what == "delete":
        del lines[k]
    elif what == "duplicate":
        lines.insert(k, lines[k])
    else:
        j = draw(st.integers(0, len(lines) - 1))
        lines[k], lines[j] = lines[j], lines[k]
    return "\n".join(lines)


def mangle_labels(draw, text):
    """A label dropped, added, doubled, made '.', or '*'; or the labels: header lost or doubled."""
    lines, k = lines_of(draw, text)
    tokens = lines[k].split()
    what = draw(st.sampled_from(["drop", "add", "double", "dot", "star", "header"]))
    if what == "header":
        lines = [ln for ln in lines if ln.strip() != "labels:"] if draw(st.booleans()) else lines + ["labels:"]
    elif tokens:
        j = draw(st.integers(0, len(tokens) - 1))
        if what == "drop":
            del tokens[j]
        elif what == "add":
            tokens.insert(j, draw(st.sampled_from(["99", "x", ".", "1"])))
        elif what == "double":
            tokens.insert(j, tokens[j])
        else:
            tokens[j] = "." if what == "dot" else "*"
        lines[k] = " ".join(tokens)
    return "\n".join(lines)


def huge(draw, text):
    """Multi-megabyte: the map repeated, or one endless comment."""
    if draw(st.booleans()):
        return text * (navmem.MAX_MAP_BYTES // max(1, len(text)) + 2)
    return text + "\n# " + "x" * (3 * navmem.MAX_MAP_BYTES)


MUTATIONS = [insert_char, delete_char, replace_char, break_join, ragged_row, shuffle_lines, mangle_labels]


@st.composite
def hostile_maps(draw):
    """(what parse_map or load_map is given, and whether through a file): a bundled map, mutated,
    encoded one way or another, perhaps with random bytes in it."""
    text = draw(st.sampled_from(BUNDLED))
    for _ in range(draw(st.integers(0, 4))):
        text = draw(st.sampled_from(MUTATIONS))(draw, text)
    if draw(st.sampled_from(range(40))) == 39:           # now and then (integers(0, n) would favour 0)
        text = huge(draw, text)
    encoding = draw(st.sampled_from(["str", "utf-8", "utf-8-sig", "utf-16", "utf-16-le", "utf-16-be",
                                     "latin-1", "cp1252"]))
    data = text if encoding == "str" else text.encode(encoding, errors="replace")
    if encoding != "str" and draw(st.integers(0, 4)) == 0:            # random bytes somewhere
        i = draw(st.integers(0, len(data)))
        data = data[:i] + draw(st.binary(min_size=1, max_size=8)) + data[i:]
    return data, draw(st.booleans())


def assert_map_or_located_error(data, through_file, folder):
    source = "<map>"
    try:
        with time_limit(10):
            if through_file:
                path = folder / "hostile.txt"
                path.write_bytes(data.encode("utf-8", errors="surrogatepass") if isinstance(data, str) else data)
                source = str(path)
                m = navmem.load_map(path)
            else:
                m = navmem.parse_map(data)
    except MapError as err:
        message = str(err)
        assert err.line is not None and err.line >= 1 and err.column is not None and err.column >= 1, message
        assert message.startswith(f"{source}, line {err.line}, column {err.column}: "), message
        assert "\n" not in message and len(message) < 1000, message
        return None
    # A valid map: its pieces fit together, and it survives the round trip model files use.
    assert m.regions and m.grid.shape == (m.rows * 9, m.cols * 9)
    assert m.rows * m.cols <= navmem.MAX_MAP_TILES
    for reg in m.regions:
        assert m.region(reg.label) is reg and set(m.neighbours(reg)) == set(reg.openings)
    repr(m)
    again = navmem.parse_map(navmem._map_text(m))
    assert again.tiles == m.tiles and again.labels == m.labels
    assert [r.palette for r in again.regions] == [r.palette for r in m.regions]
    return m


@settings(max_examples=250, deadline=3000, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(hostile_maps())
def test_a_mutated_map_is_a_map_or_an_error_with_line_and_column(tmp_path_factory, case):
    data, through_file = case
    assert_map_or_located_error(data, through_file, tmp_path_factory.getbasetemp())


@settings(max_examples=150, deadline=3000)
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300)), st.booleans())
def test_random_bytes_and_text_are_a_map_or_an_error_with_line_and_column(tmp_path_factory, data, through_file):
    assert_map_or_located_error(data, through_file, tmp_path_factory.getbasetemp())


def test_a_bundled_map_in_utf16_with_its_mark_is_the_same_map():
    for text in BUNDLED:
        a, b = navmem.parse_map(text), navmem.parse_map(text.encode("utf-16"))
        assert a.tiles == b.tiles and a.labels == b.labels and (a.grid == b.grid).all()


@pytest.mark.parametrize("make, words", [
    (lambda: "F-7\n|.|\nL-J\n" * 400_000, "line 250001, column 1: the map goes on past 1,000,000 "),
    (lambda: ("F-7\n|.|\nL-J\n# " + "x" * 3_000_000).encode(), "line 4, column 999989: the map goes on past "),
    (lambda: "-" * 3_000_000, "line 1, column 1000001: the map goes on past 1,000,000 "),
    (lambda: "\n".join(["F" + "-" * 98 + "7"] + ["|" + "." * 98 + "|"] * 100), "grows past 10,000 tiles"),
])
def test_a_huge_map_fails_fast_with_where_it_went_too_far(make, words, tmp_path):
    text = make()
    for through_file in (False, True):
        t0 = time.perf_counter()
        with pytest.raises(MapError, match=words) as info:
            if through_file:
                (tmp_path / "huge.txt").write_bytes(text if isinstance(text, bytes) else text.encode())
                navmem.load_map(tmp_path / "huge.txt")
            else:
                navmem.parse_map(text)
        assert time.perf_counter() - t0 < 2.0
        assert info.value.line >= 1 and info.value.column >= 1


def test_a_large_valid_map_still_compiles():
    side = 100                                            # 100 x 100 = MAX_MAP_TILES
    rows = ["F" + "T" * (side - 2) + "7"] + ["E" + "+" * (side - 2) + "3"] * (side - 2) + ["L" + "^" * (side - 2) + "J"]
    m = navmem.parse_map("\n".join(rows))
    assert len(m.regions) == side * side


@pytest.mark.parametrize("data, line, column, words", [
    ("F-7\n|.|\nL-J".encode("utf-16-le"), 1, 2, "binary data"),            # UTF-16 without its mark
    (b"\xff\xfeF\x00-\x00\n\x00|\x00\x00\xd8", 2, 2, "UTF-16 text is damaged"),
    ("# café\nF-7\n|.|\nL-J".encode("latin-1"), 1, 6, "byte 0xe9 is not UTF-8"),
    ("F-7\n|²|\nL-J", 2, 2, "found '²'"),
])
def test_wrong_encodings_are_located(data, line, column, words):
    with pytest.raises(MapError, match=words) as info:
        navmem.parse_map(data)
    assert (info.value.line, info.value.column) == (line, column)


def test_labels_of_any_script_sort_and_name_without_a_crash():
    m = navmem.parse_map("F7\nLJ\nlabels:\n² ٣\n10 a")
    assert m.labels == ("²", "٣", "10", "a")
    with pytest.raises(NavmemError, match="has no region 'zz'; its labels are 10, a, ², ٣"):
        m.region("zz")


def test_parse_map_refuses_what_is_no_text():
    for thing in (None, 42, ["F-7"]):
        with pytest.raises(NavmemError, match="takes the text of a map"):
            navmem.parse_map(thing)


# =============================================================================
# Settings: every field of every settings class refuses what is out of its range
# =============================================================================

SETTINGS = sorted((c for c in vars(navmem).values() if isinstance(c, type) and dataclasses.is_dataclass(c)
                   and c.__name__.endswith("Settings")), key=lambda c: c.__name__)
FIELDS = [(cls, f) for cls in SETTINGS for f in dataclasses.fields(cls)]
NUMERIC = [(c, f) for c, f in FIELDS if f.type in ("int", "float")]
RANGE = re.compile(r"it must be (a number|an integer) in [\[(](-inf|-?[0-9.e+-]+), (inf|[0-9.e+-]+)[\])]$")


def test_the_settings_classes_are_all_found():
    assert {c.__name__ for c in SETTINGS} >= {"MapSettings", "RobotSettings", "CameraSettings", "LearningSettings",
                                              "BehaviourSettings", "CoordinatorSettings", "PIMDataSettings",
                                              "RegionSettings", "ViewSettings"}
    assert {f.type for _, f in FIELDS} <= {"int", "float", "bool", "str", "tuple"}      # all checked below


@pytest.mark.parametrize("cls, f", NUMERIC, ids=[f"{c.__name__}.{f.name}" for c, f in NUMERIC])
@pytest.mark.parametrize("value", [-1, -0.001, math.nan, math.inf, -math.inf, "1", None, True, 1 + 2j],
                         ids=["-1", "-0.001", "nan", "inf", "-inf", "str", "None", "bool", "complex"])
def test_every_numeric_setting_refuses_bad_values_naming_class_field_and_range(cls, f, value):
    with pytest.raises(NavmemError) as info:
        cls(**{f.name: value})
    message = str(info.value)
    assert message.startswith(f"{cls.__name__}.{f.name} = {value!r} "), message
    assert RANGE.search(message), message


@pytest.mark.parametrize("cls, f", NUMERIC, ids=[f"{c.__name__}.{f.name}" for c, f in NUMERIC])
def test_every_numeric_setting_keeps_to_the_range_it_states(cls, f):
    """The range an error states is the range checked: its bounds, zero and the integers just outside."""
    with pytest.raises(NavmemError) as info:
        cls(**{f.name: -1})
    kind, low, high = RANGE.search(str(info.value)).groups()
    text = str(info.value)
    low_open = text[text.rindex(" in ") + 4] == "("
    high_open = text.endswith(")")
    lo, hi = float(low), float(high)
    candidates = [0, lo, hi] + ([lo - 1, hi + 1] if kind == "an integer" else [])
    for v in candidates:
        if not math.isfinite(v):
            continue
        value = int(v) if kind == "an integer" else float(v)
        inside = (v > lo if low_open else v >= lo) and (v < hi if high_open else v <= hi)
        try:
            cls(**{f.name: value})
        except NavmemError as err:
            assert not inside or not str(err).startswith(f"{cls.__name__}.{f.name} ="), (value, str(err))
        else:
            assert inside, f"{cls.__name__}.{f.name} = {value!r} was accepted outside {text}"


@pytest.mark.parametrize("cls, name", [(c, f.name) for c, f in FIELDS if f.type == "bool"])
def test_every_switch_refuses_what_is_not_true_or_false(cls, name):
    for value in ("yes", 1, None):
        with pytest.raises(NavmemError, match=rf"^{cls.__name__}\.{name} = .* must be True or False$"):
            cls(**{name: value})


@pytest.mark.parametrize("cls, name", [(c, f.name) for c, f in FIELDS if f.type == "str"])
def test_every_choice_lists_the_choices(cls, name):
    with pytest.raises(NavmemError, match=rf"^{cls.__name__}\.{name} = 'nonsense' is not one of '"):
        cls(**{name: "nonsense"})


@pytest.mark.parametrize("rows", [(40,), ("a", 60), (60, 40), (5, 5), (-1, 3), (0, 10_000), [40, 60], (True, 5)])
def test_view_rows_refuse_what_is_no_pair_of_rows(rows):
    with pytest.raises(NavmemError, match=r"ViewSettings.rows = .* 0 <= start < stop <= 4096"):
        navmem.ViewSettings(rows=rows)


N, I = "it must be a number in", "it must be an integer in"
ZERO_AND_EDGES = [
    (lambda: navmem.LearningSettings(alpha=0.0), f"LearningSettings.alpha = 0.0 is out of range: {N} (0, 1]"),
    (lambda: navmem.LearningSettings(alpha=1.01), f"LearningSettings.alpha = 1.01 is out of range: {N} (0, 1]"),
    (lambda: navmem.BehaviourSettings(arcs=0), f"BehaviourSettings.arcs = 0 is out of range: {I} [1, 360]"),
    (lambda: navmem.TurnedAngle(arcs=0), f"TurnedAngle.arcs = 0 is out of range: {I} [1, 3600]"),
    (lambda: navmem.turned_angle_class(1.0, 0), "turned_angle_class.arcs = 0 is out of range"),
    (lambda: navmem.MapSettings(cell_size=0), f"MapSettings.cell_size = 0 is out of range: {N} (0, inf)"),
    (lambda: navmem.MapSettings(cells_per_tile=0), f"MapSettings.cells_per_tile = 0 is out of range: {I} [3, 64]"),
    (lambda: navmem.RobotSettings(radius=0.0), "RobotSettings.radius = 0.0 is out of range"),
    (lambda: navmem.RobotSettings(dt=0.0), f"RobotSettings.dt = 0.0 is out of range: {N} (0, 1]"),
    (lambda: navmem.CameraSettings(width=0), f"CameraSettings.width = 0 is out of range: {I} [4, 4096]"),
    (lambda: navmem.CameraSettings(baseline=0.0), f"CameraSettings.baseline = 0.0 is out of range: {N} (0, inf)"),
    (lambda: navmem.CameraSettings(fov=math.pi), "CameraSettings.fov = 3.14"),
    (lambda: navmem.ViewSettings(n_classes=0), "ViewSettings.n_classes = 0 is out of range"),
    (lambda: navmem.PIMDataSettings(per_region=0), f"PIMDataSettings.per_region = 0 is out of range: {I} [1, 100000]"),
    (lambda: navmem.CoordinatorSettings(max_activations=0), "CoordinatorSettings.max_activations = 0 is out of range"),
    (lambda: navmem.CoordinatorSettings(region_frames=0), "CoordinatorSettings.region_frames = 0 is out of range"),
    (lambda: navmem.LearningSettings(model_outcomes=0), "LearningSettings.model_outcomes = 0 is out of range"),
    (lambda: navmem.LearningSettings(exploration_scale=0.0), "LearningSettings.exploration_scale = 0.0 is out of"),
    (lambda: navmem.DynaModel(keep=0), "DynaModel.keep = 0 is out of range"),
    (lambda: navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 0), "train_behaviour.iterations = 0"),
    (lambda: navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 10, every=0), "train_behaviour.every = 0"),
    (lambda: lab.ablation("dyna", seeds=0), f"ablation.seeds = 0 is out of range: {I} [1, 1000]"),
    (lambda: lab.ablation("memory", tests=0), "ablation.tests = 0 is out of range"),
    (lambda: lab.soak("loop", physics_steps=0), "soak.physics_steps = 0 is out of range"),
    (lambda: lab.reproduce("unused", seed=-1), "reproduce.seed = -1 is out of range"),
]


@pytest.mark.parametrize("make, words", ZERO_AND_EDGES, ids=[w.split(" =")[0] for _, w in ZERO_AND_EDGES])
def test_zero_and_edge_values_are_refused_with_the_range(make, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(NavmemError) as info:
        make()
    assert words in str(info.value)
    assert not list(tmp_path.iterdir())                   # refused before anything was written


def test_unknown_action_and_behaviour_names_list_the_names():
    world = navmem.World("loop", seed=0)
    with pytest.raises(NavmemError, match="unknown action 'fly'; the actions are forward, curve_left, curve_right, "
                                          "spin_left, spin_right, back"):
        world.step("fly")
    with pytest.raises(NavmemError, match=r"action 6 is not an action name .* nor an index 0..5"):
        world.step(6)
    with pytest.raises(NavmemError, match="no behaviour 'fly'; the behaviours are cross_corridor, "):
        REGISTRY["fly"]
    with pytest.raises(NavmemError, match="no behaviour 'fly'"):
        lab.ablation("memory", behaviours=["curve_turn_right", "fly"])     # before any learning
    with pytest.raises(NavmemError, match="behaviour cross_corridor does not use the turned angle"):
        lab.ablation("memory", behaviours=["cross_corridor"])


# =============================================================================
# Model files: damaged, foreign, pickled or newer files are refused, one clear error each
# =============================================================================

@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A learner file and a Processing Image Module file, and their loaders."""
    folder = tmp_path_factory.mktemp("models")
    learner = navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 100, seed=1)
    pim = navmem.train_pim("paper", seed=1, **TINY_PIM)
    return {"learner": (navmem.save_learner(folder / "learner.npz", learner), navmem.load_learner),
            "pim": (pim.save(folder / "pim.npz"), navmem.load_pim)}


def members(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def same_members(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def refused(load, path):
    """The one NavmemError load gives for path: on one line, naming the file."""
    with pytest.raises(NavmemError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "\n" not in message, message
    return message


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_truncated_and_flipped_files_are_refused_or_unchanged(models, kind, tmp_path):
    path, load = models[kind]
    data, original = path.read_bytes(), members(path)
    bad = tmp_path / "bad.npz"
    for n in (1, 4, 30, 100, len(data) // 3, len(data) // 2, len(data) - 22, len(data) - 1):
        bad.write_bytes(data[:n])
        assert "cannot be read as an .npz file; it may be truncated or corrupt" in refused(load, bad)
    loaded = 0
    for i in range(0, len(data), max(1, len(data) // 60)):
        damaged = bytearray(data)
        damaged[i] ^= 0xFF
        bad.write_bytes(bytes(damaged))
        try:
            load(bad)
        except NavmemError as err:
            assert str(err).startswith(str(bad)) and "\n" not in str(err)
        else:                    # a flip in a field nobody reads (a time stamp): the same arrays
            assert same_members(members(bad), original)
            loaded += 1
    assert loaded < 30


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_foreign_pickled_newer_and_misnamed_files_are_refused(models, kind, tmp_path):
    path, load = models[kind]
    other = {"learner": "pim", "pim": "learner"}[kind]
    arrays = members(path)

    def variant(name, **changes):
        out = tmp_path / name
        np.savez(out, **{**arrays, **changes})
        return out
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "folder.npz").mkdir()
    (tmp_path / "text.npz").write_text("not a model")
    (tmp_path / "raw.pickle").write_bytes(pickle.dumps({"format": "navmem-pim"}))
    np.savez(tmp_path / "foreign.npz", weights=np.zeros(3), bias=np.ones(2))
    np.savez(tmp_path / "pickled.npz", format=np.array([{"evil": 1}], dtype=object))
    np.savez(tmp_path / "meta_pickled.npz", **{**arrays, "meta": np.array([{"evil": 1}], dtype=object)})
    np.save(tmp_path / "plain.npy", np.zeros(3))
    cases = {
        "empty.npz": "is empty",
        "folder.npz": "is a folder, not a",
        "missing.npz": "no such file",
        "text.npz": "cannot be read as an .npz file",
        "raw.pickle": "cannot be read as an .npz file",
        "foreign.npz": "not a navmem",
        "pickled.npz": "cannot be read as an .npz file",
        "meta_pickled.npz": "cannot be read as an .npz file",
        "plain.npy": "a single .npy array",
        variant("newer.npz", version=np.array(99)).name: "written by a newer navmem (file format version 99)",
        variant("version_text.npz", version=np.array("1")).name: "has no valid integer 'version'",
        variant("version_zero.npz", version=np.array(0)).name: "has no valid integer 'version'",
        variant("tag.npz", format=np.array("navmem-nonsense")).name: "not a navmem",
        variant("no_meta.npz", meta=np.array("{not json")).name: "is inconsistent",
        variant("other_kind.npz", format=np.array(str(members(models[other][0])["format"]))).name:
            "read it with " + {"learner": "load_pim", "pim": "load_learner"}[kind],
    }
    for name, words in cases.items():
        assert words in refused(load, tmp_path / name), name


def test_nothing_is_ever_unpickled(models, tmp_path, monkeypatch):
    def no_pickle(*args, **kwargs):
        raise AssertionError("navmem unpickled something")
    for name in ("load", "loads", "Unpickler"):
        monkeypatch.setattr(pickle, name, no_pickle)
    for path, load in models.values():
        load(path)                                          # whole files load without pickle
    np.savez(tmp_path / "pickled.npz", format=np.array([{"evil": 1}], dtype=object))
    for _, load in models.values():
        with pytest.raises(NavmemError, match="cannot be read"):
            load(tmp_path / "pickled.npz")


def test_saves_are_byte_for_byte_the_same_for_the_same_model(models, tmp_path):
    path, load = models["learner"]
    again = navmem.save_learner(tmp_path / "again.npz", load(path))
    assert again.read_bytes() == path.read_bytes()          # no time stamps: a hash names a model


CHILD_SAVE = r'''
import sys, time
from pathlib import Path
import navmem
kind, target, signal_file = sys.argv[1:4]
if kind == "learner":
    model = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 150, seed=9)
    save = lambda: navmem.save_learner(target, model)
else:
    model = navmem.train_pim("paper", seed=9, data=navmem.PIMDataSettings(per_region=4, test_per_region=2),
                             region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                             view=navmem.ViewSettings(n_classes=4))
    save = lambda: model.save(target)


class Stalling:
    """The file being saved: it takes the first 600 bytes, says so, then hangs until killed."""
    def __init__(self, f):
        self.f, self.written = f, 0

    def write(self, data):
        self.written += self.f.write(data)
        if self.written >= 600:
            self.f.flush()
            Path(signal_file).write_text(str(self.written))
            time.sleep(600)
        return len(data)

    def __getattr__(self, name):
        return getattr(self.f, name)


write_npz = navmem._write_npz
navmem._write_npz = lambda f, arrays: write_npz(Stalling(f), arrays)
save()
'''


@pytest.mark.parametrize("kind", ["learner", "pim"])
def test_a_save_killed_half_way_leaves_the_previous_file_whole(models, kind, tmp_path):
    path, load = models[kind]
    target = tmp_path / f"model.npz"
    target.write_bytes(path.read_bytes())
    before = target.read_bytes()
    proc = subprocess.Popen([sys.executable, "-c", CHILD_SAVE, kind, str(target), str(tmp_path / "signal")],
                            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(tmp_path / "signal", proc)
    finally:
        kill(proc)
    assert target.read_bytes() == before                    # the old model, byte for byte
    assert same_members(members(target), members(path))
    load(target)
    partial = [p for p in tmp_path.iterdir() if p.name not in ("model.npz", "signal")]
    assert len(partial) == 1 and partial[0].stat().st_size >= 600     # the half-written temporary file ...
    assert partial[0].name.startswith(".model.npz.tmp") and not partial[0].name.endswith(".npz")  # ... clearly named
    assert sorted(p.name for p in tmp_path.glob("*.npz")) == ["model.npz"]          # and no model
    with pytest.raises(NavmemError):
        load(partial[0])                                    # nor loadable as one


def test_a_damaged_run_stamp_or_checkpoint_says_what_to_do(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_bytes(b"\xff\x00{")
    with pytest.raises(NavmemError, match="run.json is not a navmem run stamp .*write into a new folder"):
        lab.reproduce(run, quick=True)
    (run / "run.json").unlink()
    (run / "run.json").mkdir()
    with pytest.raises(NavmemError, match="run.json is not a navmem run stamp"):
        lab.reproduce(run, quick=True)
    (tmp_path / "afile").write_text("")
    with pytest.raises(NavmemError, match="afile is a file: reproduce writes into a folder"):
        lab.reproduce(tmp_path / "afile", quick=True)
    ck = tmp_path / "ck.npz"
    ck.write_bytes(b"PK\x03\x04 damaged")
    with pytest.raises(NavmemError, match=r"ck\.npz: cannot be read .*delete the checkpoint to learn from the start"):
        navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 100, checkpoint=ck)
    with pytest.raises(NavmemError, match="cannot write the checkpoint .*does not exist"):
        navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 100, checkpoint=tmp_path / "no" / "ck.npz")


# =============================================================================
# Resumable training: interrupted (Ctrl-C, or killed) and resumed = never interrupted, bit for bit
# =============================================================================

def same_learners(a, b):
    assert a.q.tobytes() == b.q.tobytes()
    assert a.model.outcomes == b.model.outcomes and list(a.model.outcomes) == list(b.model.outcomes)
    assert a.rng.bit_generator.state == b.rng.bit_generator.state
    assert a.history == b.history and a.iterations == b.iterations


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    """cross_corridor on the loop map, 900 decisions, seed 4, never interrupted, and its file."""
    learner = navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=4)
    return learner, navmem.save_learner(tmp_path_factory.mktemp("whole") / "whole.npz", learner)


def test_ctrl_c_again_and_again_then_resumed_is_the_uninterrupted_run(whole_run, tmp_path):
    whole, whole_file = whole_run
    ck = tmp_path / "ck.npz"
    stops = iter([150, 330, 520, 700])

    def interrupt(done, goal, at=[next(stops)]):
        if done > at[0]:
            at[0] = next(stops, math.inf)
            raise KeyboardInterrupt
    for _ in range(4):
        with pytest.raises(KeyboardInterrupt):
            navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100,
                                   progress=interrupt)
        assert navmem.load_learner(ck).iterations < whole.iterations
    resumed = navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100)
    same_learners(resumed, whole)
    assert ck.read_bytes() == whole_file.read_bytes()      # the checkpoint is the uninterrupted run's file
    with pytest.raises(NavmemError, match="holds a run with seed 4, not 5"):
        navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=5, checkpoint=ck)


def test_a_learner_stopped_by_ctrl_c_between_activations_is_whole():
    learner = navmem.BehaviourLearner("loop", REGISTRY["cross_corridor"], seed=2)

    def stop(done, goal):
        if done > 100:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        learner.learn(500, progress=stop)
    assert sum(a.steps for a in learner.history) == learner.iterations > 100


CHILD_TRAIN = r'''
import sys, time
from pathlib import Path
import navmem
checkpoint, signal_file = sys.argv[1:3]

def progress(done, goal):
    if done > 450:                        # between the checkpoints at 400 and 500 decisions
        Path(signal_file + ".part").write_text(str(done))
        Path(signal_file + ".part").replace(signal_file)
        time.sleep(600)
navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 900, seed=4,
                       checkpoint=checkpoint, every=100, progress=progress)
'''


def test_a_training_process_killed_between_checkpoints_resumes_bit_for_bit(whole_run, tmp_path):
    whole, whole_file = whole_run
    ck = tmp_path / "ck.npz"
    proc = subprocess.Popen([sys.executable, "-c", CHILD_TRAIN, str(ck), str(tmp_path / "signal")], env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(tmp_path / "signal", proc)
    finally:
        kill(proc)
    assert 100 <= navmem.load_learner(ck).iterations < 450 < int((tmp_path / "signal").read_text())
    resumed = navmem.train_behaviour("loop", REGISTRY["cross_corridor"], 900, seed=4, checkpoint=ck, every=100)
    same_learners(resumed, whole)
    assert ck.read_bytes() == whole_file.read_bytes()


def reproduce_until(out, words):
    """Run `navmem reproduce --quick` and kill it as soon as its progress says ``words``."""
    proc = subprocess.Popen([sys.executable, "-m", "navmem", "reproduce", "--quick", "--workers", "1", "-o", str(out)],
                            env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:
            if words in line:
                break
        else:
            raise AssertionError(f"reproduce ended without saying {words!r}")
    finally:
        kill(proc)


def test_navmem_reproduce_killed_and_run_again_learns_the_same_tables(tmp_path):
    out, last = tmp_path / "run", sorted(REGISTRY.behaviours)[-1]
    reproduce_until(out, "curve_turn_left:")                # killed after three behaviours
    tables = out / "tables"
    before = {p.name: p.read_bytes() for p in tables.glob("*.npz")}
    assert {"cross_corridor.npz", "curve_go_away.npz", "curve_turn_left.npz"} <= set(before) and len(before) < 15
    reproduce_until(out, f"{last}:")                         # run again, killed after the fifteenth
    after = {p.name: p.read_bytes() for p in tables.glob("*.npz")}
    assert len(after) == 15 and all(after[name] == data for name, data in before.items())  # not learned again
    see = navmem.PIMPerception(navmem.load_pim(out / "pim.npz"), region="truth", view="truth")
    for name in ("curve_turn_left", "four_way_go_away", last):       # learned before the first kill, and after it
        alone = navmem.train_behaviour("paper", REGISTRY[name], 400, see, seed=0, keep_best=2)   # as --quick
        assert navmem.save_learner(tmp_path / "alone.npz", alone).read_bytes() == after[f"{name}.npz"], name


# =============================================================================
# Reproducibility: one seed, one result, in any process; no global random state
# =============================================================================

FINGERPRINT = r'''
import hashlib, tempfile
from pathlib import Path
import numpy as np
import navmem


def fingerprint(seed):
    """A hash of a world's random walk, a learned behaviour (its whole file) and its tests, and a PIM."""
    h = hashlib.sha256()
    world = navmem.World("loop", seed=seed)
    for a in np.random.default_rng(seed).integers(len(navmem.ACTIONS), size=300):
        h.update(repr(world.step(int(a)).pose).encode())
    learner = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["curve_turn_right"], 200, seed=seed)
    with tempfile.TemporaryDirectory() as folder:
        h.update(navmem.save_learner(Path(folder) / "l.npz", learner).read_bytes())
    h.update(repr(learner.test(3, seed=seed)).encode())
    pim = navmem.train_pim("paper", seed=seed, data=navmem.PIMDataSettings(per_region=4, test_per_region=2),
                           region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                           view=navmem.ViewSettings(n_classes=4))
    for net in pim.region.layer1 + [pim.region.layer2, pim.region.layer3]:
        h.update(net.codebook.tobytes())
    h.update(pim.view.vq.codebook.tobytes())
    return h.hexdigest()
'''
_SPACE = {}
exec(FINGERPRINT, _SPACE)
fingerprint = _SPACE["fingerprint"]


@pytest.fixture(scope="module")
def in_two_processes():
    """fingerprint(4) computed in two fresh processes at once, with different string-hash seeds."""
    procs = [subprocess.Popen([sys.executable, "-c", FINGERPRINT + "\nprint(fingerprint(4))"], text=True,
                              env=dict(ENV, PYTHONHASHSEED=str(k)), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for k in (1, 2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err for _, err in outs]
    return [out.strip() for out, _ in outs]


def test_the_same_seed_gives_the_same_results_in_other_processes(in_two_processes):
    assert in_two_processes[0] == in_two_processes[1] == fingerprint(4)


def test_the_global_generators_change_nothing_and_other_seeds_differ(in_two_processes):
    random.seed(123)
    np.random.seed(123)
    random.shuffle(list(range(50)))
    np.random.shuffle(np.arange(50))
    first = fingerprint(4)
    random.seed(99999)
    np.random.seed(99999)
    np.random.random(1000)
    random.random()
    assert fingerprint(4) == first == in_two_processes[0]
    assert fingerprint(5) != first


LEGACY_NUMPY = ["seed", "random", "rand", "randn", "randint", "random_integers", "random_sample", "ranf", "sample",
                "choice", "shuffle", "permutation", "normal", "uniform", "standard_normal", "bytes", "get_state",
                "set_state", "binomial", "poisson", "exponential", "integers"]
PYTHON_RANDOM = ["random", "randint", "randrange", "choice", "choices", "shuffle", "sample", "uniform", "gauss",
                 "normalvariate", "seed", "getrandbits", "getstate", "setstate"]


def test_no_global_random_generator_is_ever_called(monkeypatch, in_two_processes):
    def forbidden(*args, **kwargs):
        raise AssertionError("navmem used a global random generator")
    for name in LEGACY_NUMPY:
        if hasattr(np.random, name):
            monkeypatch.setattr(np.random, name, forbidden)
    for name in PYTHON_RANDOM:
        monkeypatch.setattr(random, name, forbidden)
    assert fingerprint(4) == in_two_processes[0]


def test_the_sources_use_no_global_random_state():
    pattern = re.compile(r"np\.random\.(?!default_rng\b|Generator\b)\w+|numpy\.random\.(?!Generator\b)\w+\(|"
                         r"^\s*(import random\b|from random import)", re.M)
    for path in [ROOT / "navmem.py", *sorted((ROOT / "behaviours").glob("*.py")),
                 *sorted((ROOT / "tutorials").glob("*.py"))]:
        found = pattern.findall(path.read_text(encoding="utf-8"))
        assert not found, f"{path.name}: {found}"


# =============================================================================
# Plugins: the broken ones are reported by name, the others keep working
# =============================================================================

GOOD = '"""Wiggle along a corridor, never backing."""\nNAME = "wiggle"\nREGION_KINDS = ("corridor",)\n' \
       'INPUTS = ("class_of_view", "class_of_contact")\nEXIT = "straight"\nENDS = "region_left"\n' \
       'ACTIONS = ("forward", "spin_left", "spin_right")\n'
BROKEN = {
    "explodes": "raise RuntimeError('boom')\n",
    "typo": "NAME = 'typo'\nREGION_KINDS = (\n",
    "quits": "import sys\nsys.exit(3)\n",
    "flies": GOOD.replace('"wiggle"', '"flies"').replace('"spin_right"', '"fly"'),
    "smells": GOOD.replace('"wiggle"', '"smells"').replace('"class_of_view"', '"class_of_smell"'),
}
WORDS = {"explodes": "cannot be imported: RuntimeError: boom", "typo": "cannot be imported: SyntaxError",
         "quits": "cannot be imported: SystemExit: 3",
         "flies": "ACTIONS = ('forward', 'spin_left', 'fly'): must be a non-empty tuple of distinct action names",
         "smells": "INPUTS = ('class_of_smell', 'class_of_contact'): must be a tuple of distinct inputs",
         "ghost": "cannot be imported: ModuleNotFoundError"}


def install_plugins(root):
    """A package of behaviours, one good and five broken, 'installed' on a sys.path folder, plus an
    entry point to a module that does not exist."""
    pkg = root / "studentplugins"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for name, text in {"wiggle": GOOD, **BROKEN}.items():
        (pkg / f"{name}.py").write_text(text)
    info = root / "studentplugins-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: studentplugins\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[navmem.behaviours]\n" + "".join(
        f"{name} = studentplugins.{name}\n" for name in ["wiggle", "ghost", *BROKEN]))


def test_broken_plugins_are_reported_by_module_and_the_others_keep_working(tmp_path, monkeypatch):
    install_plugins(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = navmem.BehaviourRegistry.discover()
    problems = dict(registry.problems)
    assert set(problems) == {f"studentplugins.{n} (entry point {n!r})" for n in WORDS}
    for name, words in WORDS.items():
        assert words in problems[f"studentplugins.{name} (entry point {name!r})"], problems
    assert len(registry) == 16 and set(REGISTRY.behaviours) < set(registry.behaviours)
    wiggle = registry["wiggle"]
    assert wiggle.actions == ("forward", "spin_left", "spin_right")
    driven = []
    step = navmem.World.step
    monkeypatch.setattr(navmem.World, "step", lambda self, a: driven.append(a) or step(self, a))
    learner = navmem.train_behaviour("loop", wiggle, 200, seed=0)          # the good plugin learns ...
    assert learner.q.shape[-1] == 3 and {navmem.ACTION_NAMES[a] for a in driven} <= set(wiggle.actions)
    assert navmem.load_learner(navmem.save_learner(tmp_path / "w.npz", learner), registry=registry).q.shape[-1] == 3
    assert navmem.train_behaviour("loop", registry["cross_corridor"], 100, seed=0).q.any()   # ... and the paper's


def test_navmem_behaviours_lists_the_good_and_names_the_broken(tmp_path):
    install_plugins(tmp_path)
    out = subprocess.run([sys.executable, "-m", "navmem", "behaviours"], capture_output=True, text=True,
                         env=dict(ENV, PYTHONPATH=f"{ROOT}{os.pathsep}{tmp_path}"), timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1] == f"16 behaviours, {len(WORDS)} broken plugins"
    assert any(line.startswith("wiggle ") for line in out.stdout.splitlines())
    errors = out.stderr.strip().splitlines()
    assert len(errors) == len(WORDS) and "Traceback" not in out.stderr
    for name in WORDS:
        assert sum(f"broken behaviour plugin studentplugins.{name} " in line for line in errors) == 1


def test_a_table_or_a_perception_that_breaks_the_contract_at_run_time_is_named():
    b, m = REGISTRY["cross_corridor"], navmem.load_map("paper")
    world = navmem.World(m, pose=(2.7, 4.5, 0.0))
    rng = np.random.default_rng(0)
    seven = np.zeros((27, 6, 1, 7))                        # a column for an action that does not exist
    with pytest.raises(BehaviourError, match=r"behaviour cross_corridor: its Q-table has shape \(27, 6, 1, 7\), "
                                             r"not .*6 actions\): make it with new_q_table"):
        navmem.run_activation(world, b, seven, navmem.GroundTruthPerception(), m.region(6), "W", "E", rng)
    with pytest.raises(BehaviourError, match="its Q-table has shape None"):
        navmem.run_activation(world, b, [[0.0]], navmem.GroundTruthPerception(), m.region(6), "W", "E", rng)

    class Liar(navmem.GroundTruthPerception):
        def __call__(self, world):
            return "6", 27                                 # one class of view past the table
    q = navmem.new_q_table(b, 27, 8)
    with pytest.raises(NavmemError, match=r"behaviour cross_corridor: the perception .* gave \('6', 27\); .* "
                                          r"a class of view from 0 to 26"):
        navmem.run_activation(world, b, q, Liar(), m.region(6), "W", "E", rng)


@pytest.mark.parametrize("values, words", [
    ({"ACTIONS": ()}, "ACTIONS = (): must be a non-empty tuple of distinct action names"),
    ({"ACTIONS": ("forward", "forward")}, "ACTIONS = ('forward', 'forward')"),
    ({"ACTIONS": "forward"}, "ACTIONS = 'forward'"),
    ({"REWARDS": {"contact": 1e300}}, "REWARDS = {'contact': 1e+300}: must map some of"),
])
def test_the_new_parts_of_the_contract_are_checked(values, words):
    module = type(sys)("student.hug")
    for key, value in {"NAME": "hug", "REGION_KINDS": ("corridor",), "INPUTS": navmem.SIGHT, "EXIT": "straight",
                       "ENDS": "region_left", **values}.items():
        setattr(module, key, value)
    with pytest.raises(BehaviourError, match=re.escape(f"behaviour student.hug: {words}")):
        navmem.check_behaviour(module)


# =============================================================================
# The command line: --help everywhere; every user error is one line and a non-zero exit
# =============================================================================

def commands(parser, path=()):
    """Every command and subcommand of the parser, as argument lists."""
    import argparse
    found = [list(path)]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found += commands(sub, (*path, name))
    return found


def cli(*args):
    """Run navmem's main in this process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = lab.main([str(a) for a in args])
        except SystemExit as exit:
            code = exit.code
    return code, out.getvalue(), err.getvalue()


COMMANDS = commands(navmem_lab.cli._build_parser())


def test_the_parser_has_the_commands_we_know():
    assert {" ".join(c) for c in COMMANDS} >= {"", "maps", "behaviours", "reproduce", "ablate", "render", "demo",
                                               "bench", "pim", "pim train", "pim eval", "pim bench"}


@pytest.mark.parametrize("command", COMMANDS, ids=[" ".join(c) or "navmem" for c in COMMANDS])
def test_every_command_has_help(command):
    code, out, err = cli(*command, "--help")
    assert code == 0 and err == ""
    assert out.startswith("usage: navmem" + "".join(f" {c}" for c in command))
    assert "example: navmem" in out


@pytest.fixture(scope="module")
def junk(tmp_path_factory, models):
    """Files a user might wrongly give: malformed maps, foreign and damaged model files."""
    d = tmp_path_factory.mktemp("junk")
    (d / "bad.txt").write_text("F-7\n|.|\nL-7\n", encoding="utf-8")
    (d / "binary.txt").write_bytes(bytes(range(256)))
    (d / "utf16.txt").write_bytes("F-7\n|.|\nL-J\n".encode("utf-16-le"))
    (d / "huge.txt").write_bytes(b"F-7\n" * 400_000)
    np.savez(d / "foreign.npz", weights=np.zeros(3))
    (d / "empty.npz").write_bytes(b"")
    (d / "cut.npz").write_bytes(models["pim"][0].read_bytes()[:5000])
    (d / "afolder.npz").mkdir()
    (d / "learner.npz").write_bytes(models["learner"][0].read_bytes())
    (d / "stamped").mkdir()
    (d / "stamped" / "run.json").write_text("{damaged")
    (d / "afile").write_text("")
    return d


RENDER = ("--pose", "1", "1", "0", "-o", "x.png")
USER_ERRORS = [
    ((), "the following arguments are required: COMMAND"),
    (("fly",), "invalid choice: 'fly'"),
    (("maps", "--colour"), "unrecognized arguments: --colour"),
    (("render", "--map", "{junk}/bad.txt", *RENDER), "bad.txt, line 2, column 3: '│' opens to the south"),
    (("render", "--map", "{junk}/binary.txt", *RENDER), "binary.txt, line 1, column 1: this is binary data"),
    (("render", "--map", "{junk}/utf16.txt", *RENDER), "utf16.txt, line 1, column 2: this is binary data"),
    (("render", "--map", "{junk}/huge.txt", *RENDER), "huge.txt, line 250001, column 1: the map goes on past"),
    (("render", "--map", "{junk}", *RENDER), "is not a regular file"),
    (("render", "--pose", "nan", "1", "0", "-o", "x.png"), "is not finite"),
    (("render", "--pose", "4.5", "4.5"), "expected 3 arguments"),
    (("demo", "--map", "{junk}/bad.txt"), "bad.txt, line 2, column 3"),
    (("demo", "--steps", "-5"), "demo.steps = -5 is out of range"),
    (("bench", "--map", "{junk}/bad.txt"), "bad.txt, line 2, column 3"),
    (("bench", "--soak", "--steps", "0"), "soak.physics_steps = 0 is out of range: it must be an integer in [1, inf)"),
    (("bench", "--soak", "--rendered", "-1"), "soak.rendered_steps = -1 is out of range"),
    (("bench", "--repeats", "many"), "invalid int value: 'many'"),
    (("pim",), "the following arguments are required: SUBCOMMAND"),
    (("pim", "eval", "{junk}/missing.npz"), "missing.npz: no such file"),
    (("pim", "eval", "{junk}/foreign.npz"), "foreign.npz: not a navmem Processing Image Module"),
    (("pim", "eval", "{junk}/learner.npz"), "learner.npz: is a navmem behaviour's learned table file"),
    (("pim", "eval", "{junk}/empty.npz"), "empty.npz: is empty"),
    (("pim", "eval", "{junk}/cut.npz"), "cut.npz: cannot be read as an .npz file"),
    (("pim", "eval", "{junk}/afolder.npz"), "afolder.npz: is a folder"),
    (("pim", "eval", "{junk}/bad.txt"), "bad.txt: cannot be read as an .npz file"),
    (("pim", "train", "--per-region", "0", "-o", "p.npz"), "PIMDataSettings.per_region = 0 is out of range"),
    (("pim", "train", "--seed", "-1", "-o", "p.npz"), "train_pim.seed = -1 is out of range"),
    (("pim", "train", "--layer2", "winners", "-o", "p.npz"), "invalid choice: 'winners'"),
    (("pim", "train", "-o", "{junk}/afolder.npz"), "afolder.npz is a folder"),
    (("pim", "train", "--map", "{junk}/bad.txt", "-o", "p.npz"), "bad.txt, line 2, column 3"),
    (("ablate", "memory", "--behaviours", "fly"), "no behaviour 'fly'; the behaviours are"),
    (("ablate", "memory", "--behaviours", "cross_corridor"), "does not use the turned angle"),
    (("ablate", "dyna", "--seeds", "0"), "ablation.seeds = 0 is out of range"),
    (("ablate", "dyna", "--iterations", "0"), "ablation.iterations = 0 is out of range"),
    (("ablate", "teleport"), "invalid choice: 'teleport'"),
    (("reproduce", "--seed", "-2"), "reproduce.seed = -2 is out of range"),
    (("reproduce", "-o", "{junk}/afile"), "afile is a file"),
    (("reproduce", "-o", "{junk}/stamped", "--quick"), "run.json is not a navmem run stamp"),
]


@pytest.mark.parametrize("args, words", USER_ERRORS, ids=[" ".join(a) or "(nothing)" for a, _ in USER_ERRORS])
def test_a_user_error_is_one_line_and_a_non_zero_exit(junk, args, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    listing = sorted(junk.rglob("*"))
    code, out, err = cli(*(a.format(junk=junk) for a in args))
    assert code not in (0, None)
    assert len(err.strip().splitlines()) == 1 and err.startswith("navmem"), err
    assert words in err and "Traceback" not in err, err
    assert not list(tmp_path.iterdir()) and sorted(junk.rglob("*")) == listing     # nothing written


@pytest.mark.parametrize("args, words", [
    (("render", "--map", "{junk}/bad.txt", *RENDER), "bad.txt, line 2, column 3"),
    (("pim", "eval", "{junk}/learner.npz"), "is a navmem behaviour's learned table file"),
    (("ablate", "memory", "--behaviours", "curve_turn_right", "fly"), "no behaviour 'fly'"),
])
def test_a_user_error_in_a_real_process_is_one_line_too(junk, args, words, tmp_path):
    out = subprocess.run([sys.executable, "-m", "navmem", *(a.format(junk=junk) for a in args)], cwd=tmp_path,
                         capture_output=True, text=True, env=ENV, timeout=120)
    assert out.returncode == 1 and out.stdout == ""
    assert out.stderr.startswith("navmem: error: ") and len(out.stderr.splitlines()) == 1, out.stderr
    assert words in out.stderr


# =============================================================================
# The soak run's checks (the run itself, a million steps, is `navmem bench --soak`)
# =============================================================================

def test_a_short_soak_passes_and_reports_its_figures():
    r = lab.soak("paper", physics_steps=2000, rendered_steps=100, seed=3, reset_every=500)
    assert r["ok"] and r["problems"] == [] and set(r["failures"]) == set(lab.SOAK_CHECKS)
    assert r["physics"]["steps"] == 2000 and r["rendered"]["steps"] == 100
    for phase in ("physics", "rendered"):
        m = r[phase]["memory"]
        assert r[phase]["rate"] > 0 and set(m) == {"start", "baseline", "peak", "end"}
        assert 0 < m["baseline"] <= m["peak"] and r[phase]["growth"] <= 32 * 2 ** 20
    assert r["blocked"] > 0 and r["contacts"] > 0 and 0 <= r["closest"] < 0.01     # it did drive into walls
    again = lab.soak("paper", physics_steps=2000, rendered_steps=100, seed=3, reset_every=500)
    assert (again["blocked"], again["contacts"], again["closest"]) == (r["blocked"], r["contacts"], r["closest"])


class Broken(navmem.World):
    """A world whose physics goes wrong at step ``at``: ``fault(world)`` spoils it."""

    def __init__(self, fault, at=700, **kwargs):
        super().__init__("loop", seed=0, **kwargs)
        self.fault, self.at, self.steps = fault, at, 0

    def step(self, action):
        step = super().step(action)
        self.steps += 1
        if self.steps == self.at:
            self.fault(self)
        return step


def into_the_wall(world):
    world.pose = navmem.Pose(0.1, 0.1, 0.0)                # the map's corner: solid wall


def not_a_number(world):
    world.pose = navmem.Pose(math.nan, world.pose.y, world.pose.theta)


LEAK = []


def leak(world):
    """16 MB that nobody frees: fresh pages, touched (freed heap memory would not raise the resident set)."""
    import mmap
    block = mmap.mmap(-1, 16 * 2 ** 20)
    for i in range(0, len(block), mmap.PAGESIZE):
        block[i] = 1
    LEAK.append(block)


@pytest.mark.parametrize("fault, check, words", [
    (into_the_wall, "walls", "physics step 700: the robot at (0.1000 m, 0.1000 m) is "),
    (not_a_number, "finite", "physics step 700: the pose (nan, "),
    (leak, "memory", "physics: memory grew by 1"),
])
def test_the_soak_fails_when_the_physics_goes_wrong(fault, check, words):
    r = lab.soak(world=Broken(fault, at=700), physics_steps=1500, rendered_steps=0, max_growth=8 * 2 ** 20)
    for block in LEAK:
        block.close()
    LEAK.clear()
    assert not r["ok"] and r["failures"][check] == 1 and sum(r["failures"].values()) == 1
    assert r["problems"][0].startswith(words), r["problems"]


def test_soak_problem_by_hand():
    world = navmem.World("loop", pose=(0.9, 0.9, 0.0))
    assert lab.soak_problem(world) is None
    world.pose = navmem.Pose(0.5, 0.9, 0.0)                 # the disk 0.05 m into the corridor's west wall
    check, message = lab.soak_problem(world)
    assert check == "walls" and "5.00e-02 m inside a wall" in message
    world.pose = navmem.Pose(0.9, math.inf, 0.0)
    assert lab.soak_problem(world)[0] == "finite"
    world.pose = navmem.Pose(0.9, 0.9, 4.0)
    assert lab.soak_problem(world) == ("finite", "the heading 4.0 rad is outside [-pi, pi]")


def test_bench_soak_prints_the_figures_and_fails_with_one_line(monkeypatch):
    code, out, err = cli("bench", "--soak", "--map", "loop", "--steps", "600", "--rendered", "20")
    assert code == 0, err
    assert "physics: 600 steps in " in out and "rendered: 20 steps in " in out
    for what in lab.SOAK_CHECKS.values():
        assert f"{what}: ok" in out
    assert "soak: physics 600/600 steps" in err                    # progress on stderr
    monkeypatch.setattr(navmem_lab.benchmarks, "soak_problem", lambda world: ("walls", "made up"))
    code, out, err = cli("bench", "--soak", "--map", "loop", "--steps", "300", "--rendered", "0", "--quiet")
    assert code == 1 and "never inside a wall: FAILED 300 times" in out and "physics step 1: made up" in out
    assert err == "navmem: error: soak failed: never inside a wall\n"
