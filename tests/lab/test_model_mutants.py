"""Model files changed one field at a time, as a student editing them would: every meta field (and every
field of its settings) and every array, made NaN, infinite, negative, huge, empty, of the wrong type,
None or missing, and meta nested too deeply. Each mutant either raises one NavmemError naming the file
and the field, or loads and works end to end: classify a view (image module), learn 50 decisions
(learner), run a task (robot). Also a file whose part inflates past what any honest file holds is
refused from its zip directory, before the memory is spent.

The files are small ones made here; ``outcomes`` (also run by hand: python tests/lab/test_model_mutants.py)
counts what happens to every mutant."""
import json
import math
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import navmem
import navmem_lab
from navmem import NavmemError

NUMBERS = {"nan": math.nan, "inf": math.inf, "negative": -1, "negative_fraction": -0.5, "huge": 1e300,
           "huge_integer": 10 ** 30, "none": None}


def meta_mutations(value):
    """(how, new value) pairs for one meta field's value: the numbers above, an empty one, a wrong type."""
    yield from NUMBERS.items()
    yield "empty", {str: "", dict: {}, list: []}.get(type(value), "")
    yield "wrong_type", 5 if isinstance(value, str) else "x"
    yield "list", [value]


def array_mutations(x: np.ndarray):
    """(how, new array) pairs for one array: an element NaN, inf, negative, huge; empty; another type."""
    flat = x.reshape(-1)
    if flat.size and x.dtype.kind != "U":
        for how, v in (("nan", np.nan), ("inf", np.inf), ("negative", -1), ("huge", 1e300), ("big_integer", 2 ** 62)):
            y = flat.astype(np.result_type(flat.dtype, np.asarray(v).dtype))
            y[len(y) // 2] = v
            yield how, y.reshape(x.shape)
    elif flat.size:
        y = flat.copy()
        y[len(y) // 2] = "?"
        yield "odd_text", y.reshape(x.shape)
    yield "empty", x[:0] if x.ndim else np.zeros(0, x.dtype)
    yield "wrong_type", x.astype(str) if x.dtype.kind != "U" else np.zeros(x.shape, np.int64)
    yield "scalar", np.array(7)
    yield "missing", None


QUICK = ("nan", "negative", "huge", "wrong_type", "none", "empty", "missing")
"""The changes of a field the suite tries (the script tries them all)."""


def mutants(path: Path, every: bool = True):
    """Every (field, what, arrays) one-field change of the file at ``path``: field is the path to the
    changed field (meta keys, or an array's name), what says how it was changed. Not ``every``: the
    QUICK changes of each meta field, and no field of a robot's behaviours' declarations (which load_robot
    compares whole with today's)."""
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    meta = json.loads(str(arrays["meta"]))

    def with_meta(m):
        return {**arrays, "meta": np.array(json.dumps(m))}
    fields = [((key,), value) for key, value in meta.items()]
    for key, value in meta.items():
        if isinstance(value, dict):
            items = list(value.items())
            if key == "behaviours":                            # one behaviour's record is enough
                items = items[:1]
                fields += [((key, items[0][0], k), v) for k, v in items[0][1].items()]
                for k, v in items[0][1].items():
                    if isinstance(v, dict) and (every or k != "declared"):
                        fields += [((key, items[0][0], k, k2), v2) for k2, v2 in v.items()]
            fields += [((key, k), v) for k, v in items]
    for where, value in fields:
        for how, new in [*meta_mutations(value), ("missing", KeyError)]:
            if not every and how not in QUICK:
                continue
            m = json.loads(json.dumps(meta))
            inner = m
            for k in where[:-1]:
                inner = inner[k]
            if new is KeyError:
                del inner[where[-1]]
            else:
                inner[where[-1]] = new
            yield where, f"meta {'.'.join(where)} {how}", with_meta(m)
    for name, x in arrays.items():
        for how, new in array_mutations(x):
            if not every and how not in QUICK:
                continue
            changed = dict(arrays)
            if new is None:
                del changed[name]
            else:
                changed[name] = new
            yield (name,), f"{name} {how}", changed
    deep = json.dumps(meta)[:-1] + ', "deep": ' + "[" * 100_000 + "]" * 100_000 + "}"
    yield ("meta",), "meta nested 100000 deep", {**arrays, "meta": np.array(deep)}
    yield ("meta",), "meta nested 20 deep", with_meta({**meta, "deep": json.loads("[" * 20 + "]" * 20)})
    yield ("meta",), "meta a list", with_meta([meta])
    yield ("meta",), "meta bytes", {**arrays, "meta": np.array(json.dumps(meta).encode())}
    yield ("format",), "format bytes", {**arrays, "format": np.array(str(arrays["format"]).encode())}


# -- what works end to end means ---------------------------------------------------

def use_pim(pim):
    world = navmem.World(pim.map, seed=0)
    label, view = pim.classify_view(pim.cameras.render(world.random_pose()))
    assert label in pim.classes and 0 <= view < pim.view.settings.n_classes


def use_learner(learner):
    learner.learn(50)
    assert np.isfinite(learner.q).all()


def use_robot(robot):
    pim, learners = robot
    task = navmem.Coordinator(pim.map, learners, navmem.PIMPerception(pim, region="truth", view="truth"),
                              navmem.CoordinatorSettings(max_activations=4), seed=0).navigate()
    assert task.steps >= 0


KINDS = {"pim": (navmem_lab.load_pim, use_pim), "learner": (navmem_lab.load_learner, use_learner),
         "robot": (navmem_lab.load_robot, use_robot)}


def outcome(kind: str, path: Path, field: tuple) -> str:
    """What one mutant file does: 'refused' (one NavmemError naming the file and the field: the changed
    one or a field that holds it, such as the settings it is one of), 'works',
    or what went wrong: 'vague' (an error not naming the field), 'traceback: ...', 'fails in use: ...'."""
    load, use = KINDS[kind]
    try:
        loaded = load(path)
    except NavmemError as err:
        text = str(err)
        ok = text.startswith(str(path)) and "\n" not in text and any(f in text.split(": ", 1)[1] for f in field)
        return "refused" if ok else f"vague: {text}"
    except Exception as err:                    # noqa: BLE001 -- what the test is after
        return f"traceback: {type(err).__name__}: {err}"
    try:
        use(loaded)
    except Exception as err:                    # noqa: BLE001
        return f"fails in use: {type(err).__name__}: {err}"
    return "works"


@pytest.fixture(scope="session")
def small_files(tmp_path_factory, models):
    """The shared learner and image module files, and a small robot of the loop map."""
    folder = tmp_path_factory.mktemp("mutants")
    pim, learners = navmem_lab.train_robot("loop", iterations=20, seed=1, per_region=10)
    return {"learner": models["learner"][0], "pim": models["pim"][0],
            "robot": navmem_lab.save_robot(folder / "robot.npz", pim, learners)}


def train_once(train):
    """train_pim, but the same arguments give the module trained the first time (it is deterministic)."""
    trained = {}

    def once(*args, **kwargs):
        key = repr((args, sorted(kwargs.items())))
        if key not in trained:
            trained[key] = train(*args, **kwargs)
        return trained[key]
    return once


@pytest.fixture
def quick_robots(monkeypatch):
    """load_robot trains its image module again: here each is trained once."""
    monkeypatch.setattr(navmem_lab.model_files, "train_pim", train_once(navmem_lab.model_files.train_pim))


def count(kind: str, path: Path, folder: Path, every: bool = True) -> dict:
    """outcome of every mutant of ``path``: {description: outcome}."""
    out = {}
    for field, what, arrays in mutants(path, every):
        bad = folder / f"{kind}-mutant.npz"
        np.savez(bad, **arrays)
        out[what] = outcome(kind, bad, field)
    return out


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_one_field_mutant_is_refused_by_name_or_works(kind, small_files, quick_robots, tmp_path):
    found = count(kind, small_files[kind], tmp_path, every=False)
    wrong = {what: result for what, result in found.items() if result not in ("refused", "works")}
    assert not wrong, f"{len(wrong)} of {len(found)}: " + "; ".join(f"{k} -> {v}" for k, v in list(wrong.items())[:8])
    assert list(found.values()).count("refused") > len(found) * 0.8           # nearly all are refused


def inflating(path: Path, out: Path, size: int) -> Path:
    """A copy of ``path`` with one more part that inflates to ``size`` bytes of zeros (a zip bomb)."""
    out.write_bytes(path.read_bytes())
    with zipfile.ZipFile(out, "a", compression=zipfile.ZIP_DEFLATED) as z, z.open("bomb.npy", "w", force_zip64=True) as f:
        chunk = bytes(1 << 20)
        for _ in range(size >> 20):
            f.write(chunk)
    return out


def test_a_part_that_would_inflate_past_any_honest_file_is_refused_unread(small_files, tmp_path, monkeypatch):
    bomb = inflating(small_files["learner"], tmp_path / "bomb.npz", 100 << 20)
    assert bomb.stat().st_size < 1_000_000
    read = []
    monkeypatch.setattr(zipfile.ZipFile, "open", lambda self, *a, **k: read.append(a) or pytest.fail("read"))
    with pytest.raises(NavmemError, match=r"bomb\.npz: its part 'bomb.npy' would inflate to 104,857,600 bytes.*"
                                          r"refused unread"):
        navmem_lab.load_learner(bomb)
    assert not read                                          # not one part was opened


if __name__ == "__main__":                                  # counts, for the closing note
    import tempfile
    import time
    sys.path.insert(0, str(Path(__file__).parents[1]))       # run with PYTHONPATH=. for this checkout's navmem
    from helpers import TINY_PIM
    navmem_lab.model_files.train_pim = train_once(navmem_lab.model_files.train_pim)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        learner = navmem.train_behaviour("loop", navmem.BehaviourRegistry.discover()["cross_corridor"], 100, seed=1)
        pim, learners = navmem_lab.train_robot("loop", iterations=20, seed=1, per_region=10)
        files = {"learner": navmem_lab.save_learner(folder / "learner.npz", learner),
                 "pim": navmem_lab.save_pim(folder / "pim.npz", navmem_lab.train_pim("paper", seed=1, **TINY_PIM)),
                 "robot": navmem_lab.save_robot(folder / "robot.npz", pim, learners)}
        for kind, path in files.items():
            t0 = time.perf_counter()
            found = count(kind, path, folder)
            tally = {}
            for what, result in found.items():
                tally[result.split(":")[0]] = tally.get(result.split(":")[0], 0) + 1
                if result.split(":")[0] not in ("refused", "works") or ("-v" in sys.argv and result == "works"):
                    print("   ", kind, what, "->", result[:300])
            print(kind, len(found), "mutants:", tally, f"({time.perf_counter() - t0:.1f} s)")
