"""navmem_lab.sweeps: the same rows wherever the runs run, resuming, the aggregate, the command line."""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import navmem
import navmem_lab as lab

ROOT = Path(navmem.__file__).resolve().parent
# Tiny budgets: a run takes a tenth of a second or so.
MEMORY = lab.SweepSpec("memory", behaviours=("curve_turn_right",), seeds=3, iterations=200, tests=5)
DYNA = lab.SweepSpec("dyna", behaviours=("curve_turn_left",), seeds=2, iterations=200, tests=4)


def learning(rows):
    """The rows without their timing, which is all that may differ between two runs of a seed."""
    return [{k: v for k, v in row.items() if k not in lab.SWEEP_TIMING} for row in rows]


@pytest.fixture(scope="module")
def memory_rows():
    return lab.sweep(MEMORY, workers=0).rows


def run_cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "navmem_lab", *args], capture_output=True, text=True, env=env, **kw)


# -- the spec and its runs ------------------------------------------------------

def test_a_grid_is_every_combination_of_its_values():
    spec = lab.SweepSpec("grid", {"alpha": ("0.3", "0.6"), "arcs": (1, 8)}, seeds=2, iterations=100)
    assert spec.axes == ("alpha", "arcs")
    assert spec.settings() == [(("alpha", 0.3), ("arcs", 1)), (("alpha", 0.3), ("arcs", 8)),
                               (("alpha", 0.6), ("arcs", 1)), (("alpha", 0.6), ("arcs", 8))]
    assert len(spec.runs()) == 4 * 2 * 2                       # settings x default behaviours x seeds
    assert spec.behaviours == ("cross_corridor", "curve_turn_right")
    assert MEMORY.axes == ("arcs",) and MEMORY.grid == (("arcs", (8, 1)),) and MEMORY.metric == "success"
    assert lab.SweepSpec("memory", iterations=100).behaviours[:2] == ("curve_turn_left", "curve_turn_right")
    assert "6 runs" in repr(MEMORY)


@pytest.mark.parametrize("grid, message", [
    ({"beta": (1, 2)}, "--set beta: no such setting; the settings a sweep can vary are alpha, gamma,"),
    ({"beta": (1, 2)}, "random_phase (LearningSettings); arcs, release_steps,"),
    ({"alpha": (0.3, 1.5)}, "LearningSettings.alpha = 1.5 is out of range: it must be a number in (0, 1]"),
    ({"arcs": ("abc",)}, "arcs = 'abc': it must be an integer"),
    ({"arcs": ("2.5",)}, "arcs = '2.5': it must be an integer"),
    ({"arcs": (0,)}, "BehaviourSettings.arcs = 0 is out of range: it must be an integer in [1, 360]"),
    ({"end_on_contact": ("maybe",)}, "end_on_contact = 'maybe': it must be true or false"),
    ({"alpha": (0.3, 0.3)}, "--set alpha: a value is repeated"),
    ({"alpha": ()}, "--set alpha: give at least one value"),
    ({}, "the grid experiment needs a setting to vary: --set FIELD=V1,V2,..."),
])
def test_bad_settings_are_refused_naming_the_field(grid, message):
    with pytest.raises(navmem.NavmemError) as err:
        lab.SweepSpec("grid", grid, iterations=100)
    assert message in str(err.value)


def test_other_bad_specs_are_refused():
    with pytest.raises(navmem.NavmemError, match="--set arcs: the memory ablation varies it itself"):
        lab.SweepSpec("memory", {"arcs": (2, 4)})
    with pytest.raises(navmem.NavmemError, match="is not one of 'memory', 'dyna', 'grid'"):
        lab.SweepSpec("nope")
    with pytest.raises(navmem.NavmemError, match="no behaviour 'nope'; the behaviours are cross_corridor"):
        lab.SweepSpec("dyna", behaviours=("nope",))
    with pytest.raises(navmem.NavmemError, match="applies nowhere on map 'loop'"):
        lab.SweepSpec("dyna", behaviours=("four_way_left",), map="loop")
    with pytest.raises(navmem.NavmemError, match=r"SweepSpec.seeds = 0 is out of range"):
        lab.SweepSpec("dyna", seeds=0)
    with pytest.raises(navmem.NavmemError, match=r"\.jsonl: one JSON object a line"):
        lab.sweep(MEMORY, "rows.json", workers=0)
    assert lab.parse_sweep_setting("alpha=0.3, 0.6") == ("alpha", ("0.3", "0.6"))
    with pytest.raises(navmem.NavmemError, match="write FIELD=VALUE,VALUE"):
        lab.parse_sweep_setting("alpha")


# -- the same rows wherever they run -----------------------------------------------

def test_a_run_is_a_pure_function_of_its_arguments(memory_rows):
    setting, behaviour, seed = MEMORY.runs()[1]
    row = lab.sweep_run(MEMORY, setting, behaviour, seed)
    assert learning([row]) == learning([memory_rows[1]])
    assert list(row) == list(MEMORY.columns)
    assert row["arcs"] == 8 and row["seed"] == 1 and row["behaviour"] == "curve_turn_right"
    assert 0 <= row["success"] <= 1 and row["activations"] >= 1 and row["seconds"] > 0


def test_the_memory_sweep_measures_what_navmem_ablate_does(memory_rows):
    # ablation() is an independent loop over the same seeds: one row per seed there, per run here.
    ablate = lab.ablation("memory", seeds=3, iterations=200, behaviours=["curve_turn_right"], tests=5)
    assert [values for _, _, _, _, values in ablate] == [
        [r["success"] for r in memory_rows if r["arcs"] == arcs] for arcs in (8, 1)]


def test_same_rows_in_this_process_and_in_local_processes(tmp_path, memory_rows):
    result = lab.sweep(MEMORY, tmp_path / "rows.csv", workers=2)
    assert result.where == "2 local processes" and result.ran == 6
    assert learning(result.rows) == learning(memory_rows)
    again = lab.sweep(MEMORY, tmp_path / "rows.csv", workers=2)      # read back from the file: the same values
    assert again.ran == 0 and again.resumed == 6 and again.rows == result.rows


def test_same_rows_on_a_dask_local_cluster(tmp_path, memory_rows):
    distributed = pytest.importorskip("distributed")   # in the test extra: CI runs this
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, worker_dashboard_address=None) as cluster:
        result = lab.sweep(MEMORY, tmp_path / "rows.jsonl", scheduler=cluster.scheduler_address)
        assert "Dask cluster" in result.where and "(2 workers)" in result.where
        assert learning(result.rows) == learning(memory_rows)
        with lab.dask_executor(cluster.scheduler_address) as (executor, workers):   # any executor will do
            again = lab.sweep(DYNA, executor=executor)
        assert workers == 2
    assert learning(again.rows) == learning(lab.sweep(DYNA, workers=0).rows)


def test_an_unreachable_scheduler_is_one_clear_error():
    pytest.importorskip("distributed")
    with pytest.raises(navmem.NavmemError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        with lab.dask_executor("tcp://127.0.0.1:9", timeout=0.5):
            pass


# -- the file: rows as they arrive, resuming ----------------------------------------

class Stop(KeyboardInterrupt):
    pass


def stop_after(n):
    """A progress callback that interrupts the sweep (as Ctrl-C would) once n rows have arrived."""
    def say(message):
        if f" sweep {n}/" in message:
            raise Stop
    return say


@pytest.mark.parametrize("suffix", [".csv", ".jsonl"])
def test_an_interrupted_sweep_keeps_its_rows_and_resumes(tmp_path, suffix, memory_rows):
    out = tmp_path / f"rows{suffix}"
    with pytest.raises(Stop):
        lab.sweep(MEMORY, out, workers=0, progress=stop_after(2))
    lines = out.read_text().splitlines()
    assert len(lines) == 2 + (suffix == ".csv")                      # two rows (and the header)
    told = []
    result = lab.sweep(MEMORY, out, workers=0, progress=told.append)
    assert (result.resumed, result.ran, result.dropped) == (2, 4, False)
    assert "resuming from 2 runs found in" in " ".join(told)
    assert learning(result.rows) == learning(memory_rows)            # the same set as never interrupted
    lines = out.read_text().splitlines()
    assert len(lines) == 6 + (suffix == ".csv")                      # each run once
    if suffix == ".jsonl":
        assert [json.loads(line)["seed"] for line in lines] == [0, 1, 2, 0, 1, 2]


@pytest.mark.parametrize("suffix", [".csv", ".jsonl"])
def test_a_truncated_last_line_is_dropped_and_run_again(tmp_path, suffix, memory_rows):
    out = tmp_path / f"rows{suffix}"
    lab.sweep(MEMORY, out, workers=0)
    whole = out.read_bytes()
    out.write_bytes(whole[:-9])                                      # killed in the middle of the last row
    told = []
    result = lab.sweep(MEMORY, out, workers=0, progress=told.append)
    assert (result.resumed, result.ran, result.dropped) == (5, 1, True)
    assert any("dropped a truncated last line" in m for m in told)
    assert learning(result.rows) == learning(memory_rows)
    assert len(out.read_bytes().splitlines()) == len(whole.splitlines())
    out.write_bytes(whole[:7])                                       # killed while writing the first line
    assert lab.sweep(MEMORY, out, workers=0).ran == 6


def test_a_killed_command_resumes(tmp_path):
    out = tmp_path / "rows.csv"
    args = ["sweep", "memory", "--behaviours", "curve_turn_right", "--seeds", "12", "--iterations", "200",
            "--tests", "5", "--workers", "0", "-o", str(out), "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "navmem_lab", *args], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 4):
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)                                # no chance to clean up
    proc.wait()
    kept = out.read_text().count("\n") - 1
    assert 3 <= kept < 24
    done = run_cli(*args)
    assert done.returncode == 0, done.stderr
    assert f"{kept} found in" in done.stdout and "24 runs" in done.stdout
    assert out.read_text().count("\n") == 25


def test_a_file_of_another_sweep_is_refused_and_left_alone(tmp_path):
    out = tmp_path / "rows.csv"
    lab.sweep(MEMORY, out, workers=0)
    before = out.read_bytes()
    cases = [
        (DYNA, "holds a sweep with the columns experiment,map,iterations,tests,behaviour,arcs,"),
        (lab.SweepSpec("memory", behaviours=("curve_turn_right",), seeds=3, iterations=300, tests=5),
         "line 2: a run of iterations 200, and this sweep's iterations is 300: write to another file"),
        (lab.SweepSpec("grid", {"arcs": (8, 1)}, behaviours=("curve_turn_right",), iterations=200, tests=5),
         "line 2: a run of experiment 'memory', and this sweep's experiment is 'grid'"),
    ]
    for spec, message in cases:
        with pytest.raises(navmem.NavmemError) as err:
            lab.sweep(spec, out, workers=0)
        assert message in str(err.value)
        assert out.read_bytes() == before
    jsonl = tmp_path / "rows.jsonl"
    lab.sweep(MEMORY, jsonl, workers=0)
    with pytest.raises(navmem.NavmemError, match="holds a sweep with the columns experiment,map,iterations,tests,"
                                                 "behaviour,arcs,seed,"):
        lab.sweep(DYNA, jsonl, workers=0)
    foreign = tmp_path / "notes.csv"
    foreign.write_text("my own notes, no newline")
    with pytest.raises(navmem.NavmemError, match="is not a navmem sweep file"):
        lab.sweep(MEMORY, foreign, workers=0)
    assert foreign.read_text() == "my own notes, no newline"
    out.write_bytes(before.replace(b",200,5,curve_turn_right,8,1,", b",200,5,curve_turn_right,8,x,"))
    with pytest.raises(navmem.NavmemError, match=r"line 3: cannot read this row \(seed = 'x'"):
        lab.sweep(MEMORY, out, workers=0)


def test_a_file_can_grow_by_more_seeds(tmp_path, memory_rows):
    out = tmp_path / "rows.jsonl"
    small = lab.SweepSpec("memory", behaviours=("curve_turn_right",), seeds=2, iterations=200, tests=5)
    lab.sweep(small, out, workers=0)
    result = lab.sweep(MEMORY, out, workers=0)
    assert (result.resumed, result.ran) == (4, 2)
    assert learning(result.rows) == learning(memory_rows)


# -- the aggregate ---------------------------------------------------------------

def test_learned_after_counts_activations_to_a_run_of_successes():
    def acts(outcomes):
        return [navmem.Activation("b", "1", "N", "S", 1, 0.0, 0, o) for o in outcomes]
    ok, bad = "right_region", "timeout"
    assert lab.learned_after(acts([bad, ok, ok, bad, ok, ok, ok]), run=3) == 7
    assert lab.learned_after(acts([ok, ok]), run=3) is None
    assert lab.learned_after(acts(["released"] * 5)) == 5


def test_the_table_aggregates_over_seeds():
    spec = lab.SweepSpec("dyna", behaviours=("curve_turn_left",), seeds=3, iterations=200, tests=4)
    made = []
    for (setting, behaviour, seed), (after, activations) in zip(
            spec.runs(), [(10, 30), (None, 40), (20, 30), (6, 9), (8, 9), (10, 9)]):
        made.append({"behaviour": behaviour, **dict(setting), "seed": seed, "learned_after": after,
                     "activations": activations, "success": 1.0})
    result = lab.SweepResult(spec, made, 0, 6, False, "by hand", 0.0)
    planning, plain = lab.sweep_table(result)                     # learned_after, the dyna default
    assert planning["setting"] == {"planning_steps": 5} and planning["values"] == [10.0, 40.0, 20.0]
    assert planning["mean"] == pytest.approx(70 / 3)               # a run that never learned counts all 40
    assert plain["mean"] == 8.0 and plain["sd"] == 2.0
    assert (plain["low"], plain["high"]) == pytest.approx((8 - 4.302653 * 2 / math.sqrt(3),
                                                          8 + 4.302653 * 2 / math.sqrt(3)), abs=1e-5)
    text = lab.format_sweep_table(result)
    assert "planning_steps" in text and "[3.03, 13]" in text
    assert lab.sweep_table(result, "success")[0]["sd"] == 0.0
    with pytest.raises(navmem.NavmemError, match="is not one of 'success'"):
        lab.sweep_table(result, "speed")


def test_the_plot_is_written(tmp_path, memory_rows):
    result = lab.SweepResult(MEMORY, memory_rows, 6, 0, False, "", 0.0)
    path = lab.plot_sweep(result, tmp_path / "sweep.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- the command line --------------------------------------------------------------

def test_the_command_line_sweeps_prints_the_table_and_plots(tmp_path):
    out, png = tmp_path / "grid.csv", tmp_path / "grid.png"
    args = ["sweep", "grid", "--set", "alpha=0.3,0.6", "--set", "arcs=1,8", "--behaviours", "curve_turn_right",
            "--seeds", "2", "--iterations", "150", "--tests", "3", "--workers", "2", "-o", str(out), "--plot", str(png)]
    first = run_cli(*args)
    assert first.returncode == 0, first.stderr
    assert "test success" in first.stdout and "95% interval" in first.stdout
    assert "8 runs (8 run on 2 local processes)" in first.stdout
    assert "grid sweep 8/8: curve_turn_right" in first.stderr and "curve_turn_right alpha=0.6, arcs=8 seed 1:" in first.stderr
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert out.read_text().splitlines()[0].startswith("experiment,map,iterations,tests,behaviour,alpha,arcs,seed")
    again = run_cli(*args[:-2], "--quiet", "--metric", "test_contacts")
    assert again.returncode == 0 and again.stderr == ""
    assert "8 runs (8 found in" in again.stdout and "contacts of a test activation" in again.stdout


@pytest.mark.parametrize("args, message", [
    (["grid", "--set", "beta=1,2"], "navmem: error: --set beta: no such setting; the settings a sweep can vary are"),
    (["grid", "--set", "alpha=2"], "navmem: error: LearningSettings.alpha = 2.0 is out of range"),
    (["grid", "--set", "alpha"], "navmem: error: --set 'alpha': write FIELD=VALUE,VALUE"),
    (["grid"], "navmem: error: the grid experiment needs a setting to vary"),
    (["memory", "-o", "rows.json"], "navmem: error: -o rows.json: a sweep writes .csv or .jsonl files"),
    (["memory", "--plot", "plot.jpg"], "navmem: error: --plot plot.jpg: the plot must be a .png file"),
    (["memory", "--workers", "-1"], "navmem: error: sweep.workers = -1 is out of range"),
    (["memory", "--workers", "1", "--scheduler", "tcp://127.0.0.1:9"], "argument --scheduler: not allowed with"),
    (["nope"], "argument experiment: invalid choice: 'nope'"),
])
def test_command_line_errors_are_one_line(args, message, tmp_path):
    out = run_cli("sweep", *args, "--iterations", "100", cwd=tmp_path)
    assert out.returncode != 0 and out.stdout == ""
    assert message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_without_distributed_the_scheduler_says_how_to_install_it():
    code = ("import sys; sys.modules['distributed'] = None; import navmem_lab as lab; "
            "sys.exit(lab.main(['sweep', 'memory', '--scheduler', 'tcp://127.0.0.1:9', '--quiet']))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.returncode == 1
    assert out.stderr.strip() == ("navmem: error: sweeps on a Dask cluster need the optional extra: "
                                  "pip install 'navmem[dask]' (or pip install 'dask[distributed]')")


def test_help_has_an_example_and_the_bench_measures_the_speed_up():
    assert "example: navmem sweep grid --set alpha=" in run_cli("sweep", "--help").stdout
    r = lab.bench_sweep(workers=(1, 2), seeds=2, iterations=100)
    assert r["runs"] == 4 and set(r["rates"]) == {1, 2} and min(r["rates"].values()) > 0
    assert r["speedup"] == pytest.approx(r["rates"][2] / r["rates"][1])


# -- damaged files: every kept row is checked against its column ----------------------

def row_is_sound(row):
    """An independent look at a row: success a fraction, counts whole and >= 0, rewards finite (and no
    larger than any run could get), learned_after empty or a positive whole number no larger than the
    activations."""
    def count(v):
        return isinstance(v, int) and not isinstance(v, bool) and v >= 0
    return (0 <= row["success"] <= 1 and count(row["seed"]) and count(row["activations"]) and row["activations"] >= 1
            and (row["learned_after"] is None or count(row["learned_after"]) and 1 <= row["learned_after"]
                 <= row["activations"])
            and all(math.isfinite(row[c]) for c in ("test_reward", "test_contacts", "seconds"))
            and abs(row["test_reward"]) <= 1e12 and 0 <= row["test_contacts"] <= 1e6 and 0 <= row["seconds"] <= 1e7
            and row["arcs"] in (1, 8) and row["behaviour"] == "curve_turn_right")


VALUES = {"nan": math.nan, "inf": math.inf, "negative": -1, "fraction_above_one": 5.0, "huge": 1e308,
          "huge_integer": 10 ** 30, "zero": 0, "empty": "", "wrong_type": "x", "boolean": True, "null": None}
CELLS = {"nan": "nan", "inf": "inf", "negative": "-1", "fraction_above_one": "5.0", "huge": "1e308",
         "huge_integer": str(10 ** 30), "zero": "0", "empty": "", "wrong_type": "x", "boolean": "true"}


@pytest.mark.parametrize("suffix", [".csv", ".jsonl"])
def test_every_damaged_cell_of_a_kept_row_is_refused_naming_line_and_column(tmp_path, suffix):
    out = tmp_path / f"rows{suffix}"
    spec = lab.SweepSpec("memory", behaviours=("curve_turn_right",), seeds=1, iterations=100, tests=2)
    lab.sweep(spec, out, workers=0)
    lines = out.read_text().splitlines()
    header = lines[0].split(",") if suffix == ".csv" else list(json.loads(lines[0]))
    line = len(lines)                                       # the last row, line by line number
    refused = kept = 0
    for c in header:
        for how, cell in (CELLS if suffix == ".csv" else VALUES).items():
            if suffix == ".csv":
                cells = lines[-1].split(",")
                cells[header.index(c)] = cell
                damaged = ",".join(cells)
            else:
                row = json.loads(lines[-1])
                row[c] = cell
                damaged = json.dumps(row)
            out.write_text("\n".join(lines[:-1] + [damaged]) + "\n")
            try:
                result = lab.saved_rows(spec, out)
            except navmem.NavmemError as err:
                assert str(err).startswith(f"{out}, line {line}:") and "\n" not in str(err), (c, how, err)
                assert c in str(err) or c in ("experiment", "map", "iterations", "tests", "view", "behaviour",
                                               "arcs", "seed"), (c, how, str(err))
                refused += 1
            else:
                assert result is None or all(row_is_sound(r) for r in result.rows), (c, how, result.rows)
                kept += 1
    assert refused > 3 * kept
    deep = "[" * 100_000 + "]" * 100_000
    for damaged in ([json.dumps({**json.loads(lines[-1]), "success": None})[:-1] + ', "x": ' + deep + "}"]
                    if suffix == ".jsonl" else ["x" * 200_000 + "," + lines[-1]]):
        out.write_text("\n".join(lines[:-1] + [damaged]) + "\n")
        with pytest.raises(navmem.NavmemError, match=rf"line {line}: cannot read this row"):
            lab.saved_rows(spec, out)


# -- Ctrl-C at the start of the workers; no worker outlives its parent ------------------

def children(pid):
    """The live (not zombie) child processes of ``pid``, from /proc."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


SWEEP_ARGS = ["sweep", "memory", "--behaviours", "curve_turn_right", "--seeds", "6", "--iterations", "200",
              "--tests", "5", "--workers", "2"]

CTRL_C_AT_WORKERS_START = r'''
import concurrent.futures, os, signal, sys
from pathlib import Path
import navmem_lab.cli
spawn = concurrent.futures.ProcessPoolExecutor._spawn_process


def spawn_then_ctrl_c(self):            # the moment a worker has started, still importing: Ctrl-C to all
    spawn(self)
    if len(self._processes) == 2:
        Path(sys.argv[1]).write_text(" ".join(map(str, self._processes)))
        os.killpg(os.getpgid(0), signal.SIGINT)
concurrent.futures.ProcessPoolExecutor._spawn_process = spawn_then_ctrl_c
sys.exit(navmem_lab.cli.main(sys.argv[2:]))
'''


@pytest.mark.skipif(not Path("/proc").is_dir() or not hasattr(signal, "pthread_sigmask"), reason="POSIX /proc")
def test_ctrl_c_as_the_workers_start_stops_the_sweep_with_one_line(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", CTRL_C_AT_WORKERS_START, str(tmp_path / "workers"), *SWEEP_ARGS,
                           "-o", str(tmp_path / "rows.csv"), "--quiet"], capture_output=True, text=True, env=env,
                          start_new_session=True, timeout=120)
    assert proc.returncode == 130, proc.stderr                      # never lost, never a traceback
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("navmem: interrupted"), proc.stderr
    workers = [int(p) for p in (tmp_path / "workers").read_text().split()]
    deadline = time.monotonic() + 5
    while any(alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(p) for p in workers)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads the processes from /proc")
def test_no_worker_outlives_a_parent_killed_by_sigkill(tmp_path):
    out = tmp_path / "rows.csv"
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-m", "navmem_lab", *SWEEP_ARGS, "-o", str(out), "--quiet"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 2):
            time.sleep(0.05)                                        # a row: the workers are at work
        workers = [p for p in children(proc.pid) if "python" in Path(f"/proc/{p}/cmdline").read_text()]
        assert len(workers) >= 2
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    deadline = time.monotonic() + 5
    while any(alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in workers if alive(p)]
