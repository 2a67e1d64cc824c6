"""navmem_lab.benchmarks: the speed figures and their bounds, and the soak run's checks (the run
itself, a million steps, is ``navmem bench --soak``)."""
import math

import numpy as np
import pytest
from helpers import cli

import navmem
import navmem_lab
import navmem_lab as lab

# -- bench ------------------------------------------------------------------------

def test_bench_api_reports_both_rates():
    rates = lab.bench("loop", repeats=1, physics_steps=300, stereo_steps=30)
    assert set(rates) == {"physics", "stereo", "stereo_pillow"}
    assert rates["physics"] > rates["stereo"] > 0 and rates["physics"] > rates["stereo_pillow"] > 0


def test_the_previous_reduction_is_pillows_resize_image_by_image():
    from PIL import Image
    images = np.random.default_rng(0).integers(0, 256, (3, 2, 40, 30, 3), dtype=np.uint8)
    got = lab.benchmarks.pillow_reduce(images, 7)
    assert got.shape == (3, 2, 7, 7, 3)
    assert (got[2, 1] == np.asarray(Image.fromarray(images[2, 1]).resize((7, 7), Image.BILINEAR))).all()


def test_bench_and_demo_refuse_bad_sizes(tmp_path):
    with pytest.raises(navmem.NavmemError, match=r"bench.stereo_steps = 3000 is out of range: it must be an integer in \[1, 100\]"):
        lab.bench("loop", repeats=1, physics_steps=100, stereo_steps=3000)
    with pytest.raises(navmem.NavmemError, match="bench.repeats = 0"):
        lab.bench("loop", repeats=0)
    with pytest.raises(navmem.NavmemError, match="demo.every = 0"):
        lab.demo(tmp_path, "loop", every=0)


# -- the soak run's checks --------------------------------------------------------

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
    assert "soak: physics 600/600: " in err and "steps/s" in err   # progress on stderr
    monkeypatch.setattr(navmem_lab.benchmarks, "soak_problem", lambda world: ("walls", "made up"))
    code, out, err = cli("bench", "--soak", "--map", "loop", "--steps", "300", "--rendered", "0", "--quiet")
    assert code == 1 and "never inside a wall: FAILED 300 times" in out and "physics step 1: made up" in out
    assert err == "navmem: error: soak failed: never inside a wall\n"


def test_the_batch_fast_path_and_vector_env_benches_report_their_figures():
    batch = lab.bench_batch("paper", sizes=(1, 3), steps=40, rendered_steps=3, repeats=1)
    assert set(batch) == {1, 3}
    rates = ("physics", "physics_loop", "rendered", "rendered_loop")
    assert all(set(f) == {*rates, "blocked", "contact"} and min(f[k] for k in rates) > 0 for f in batch.values())
    assert all(0 <= f["blocked"] <= f["contact"] <= 1 for f in batch.values())
    assert max(f["contact"] for f in batch.values()) > 0          # 40 random steps meet a wall
    clear = lab.bench_batch_clear("paper", B=3, steps=2, repeats=1)
    assert set(clear) == {"physics", "physics_loop"} and min(clear.values()) > 0
    fast = lab.bench_fast_paths("loop", pairs=16, repeats=1)
    assert set(fast) == {"one", "batch"} and all(set(f) == {"chosen", "other"} and min(f.values()) > 0
                                                 for f in fast.values())
    with pytest.raises(navmem.NavmemError, match="bench_fast_paths.pairs = 4"):
        lab.bench_fast_paths("loop", pairs=4)
    pytest.importorskip("gymnasium")
    vec = lab.bench_vector_env(num_envs=2, steps=2, repeats=1)
    assert set(vec) == {"vector", "sync"} and min(vec.values()) > 0
    env = lab.bench_env(steps=5, repeats=1)
    assert set(env) == {"small", "small_pillow", "full", "minigrid", "miniworld"}
    assert min(env[k] for k in ("small", "small_pillow", "full")) > 0
    assert all(env[k] is None or env[k] > 0 for k in ("minigrid", "miniworld"))
    with pytest.raises(navmem.NavmemError, match="bench_env.steps = 0"):
        lab.bench_env(steps=0)


def test_the_floor_of_a_stereo_step_measures_every_part_and_refuses_bad_sizes():
    f = lab.bench_floor("paper", steps=20, repeats=1)
    assert set(f) == {"physics", "rays", "gather", "reduce", "pillow", "step", "floor"}
    assert f["floor"] == pytest.approx(f["physics"] + f["rays"] + f["gather"] + f["reduce"])
    assert all(0 < v < 1e6 for v in f.values())              # every part was measured, in microseconds
    with pytest.raises(navmem.NavmemError, match="bench_floor.steps = 0"):
        lab.bench_floor("paper", steps=0)
    with pytest.raises(navmem.NavmemError, match="bench_batch_clear.B = 0"):
        lab.bench_batch_clear("paper", B=0)
    with pytest.raises(navmem.NavmemError, match="bench_batch_clear.steps = 0"):
        lab.bench_batch_clear("paper", steps=0)


def test_the_bench_report_is_formatted_beside_what_each_figure_is_measured_against():
    """format_bench on figures made up by hand: every line and ratio where `navmem bench` prints it."""
    batch = {"physics": 200.0, "physics_loop": 100.0, "rendered": 30.0, "rendered_loop": 20.0, "blocked": 0.25,
             "contact": 0.5}
    figures = {"stereo": {"physics": 5000.0, "stereo": 1000.0, "stereo_pillow": 800.0}, "batch": {64: batch},
               "clear": {"physics": 900.0, "physics_loop": 300.0},
               "floor": {"physics": 30.0, "rays": 200.0, "gather": 70.0, "reduce": 100.0, "pillow": 180.0, "step": 800.0,
                         "floor": 400.0},
               "env": None, "vector": None, "vector64": None, "fast_paths": {"one": {"chosen": 500.0, "other": 250.0},
                                                                             "batch": {"chosen": 3000.0, "other": 2000.0}},
               "pim": {"region+view": 3000.0, "per_pair": 750.0, "perception": 5000.0, "region": 9000.0, "view": 8000.0}}
    text = lab.format_bench(figures)
    assert "physics, one robot: 5,000 steps/s" in text and "RGB split): 1,000 steps/s" in text
    assert "with the previous reduction (Pillow's resize) 800 (1.25x); 0.40x the floor below" in text
    assert "    64       200       100  2.00x    5000.0 |     25%     50% |       30    20  1.50x | 33333" in text
    assert "(3.00x)" in text and "the two reductions 100 (Pillow's, before: 180) = the floor 400, at most 2,500 steps/s" in text
    assert "the whole step 800 (1,250 steps/s, 0.50x the floor)" in text
    assert "gymnasium is not installed" in text and "vector env" not in text
    figures.update(env={"small": 1500.0, "small_pillow": 1000.0, "full": 1200.0, "minigrid": 1700.0, "miniworld": None},
                   vector={"vector": 4000.0, "sync": 1000.0}, vector64={"vector": 6000.0, "sync": 2000.0})
    text = lab.format_bench(figures)
    assert ("one navmem/Paper-v0 [env-steps/s]: 10x10 images 1,500 (with Pillow's reduction, before: 1,000), "
            "image_size=100 1,200 (10x10 at 1.25x the 100x100); MiniGrid FourRooms RGB 56x56 1,700; "
            "Miniworld Hallway 100x100, one camera: not installed") in text
    assert "vector env, 16 envs of navmem/Paper-v0: native 4,000 env-steps/s, SyncVectorEnv over 16 single envs 1,000 (4.00x)" in text
    assert "vector env, 64 envs of navmem/Paper-v0: native 6,000 env-steps/s, SyncVectorEnv over 64 single envs 2,000 (3.00x)" in text
    assert "every disparity at once 500, one at a time 250 (2.00x)" in text and "every one at once 2,000 (1.50x)" in text
    assert "3,000 stereo pairs/s; a pair a call 750 (4.00x)" in text
