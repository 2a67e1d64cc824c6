"""navmem_lab.batched: Robots steps B robots as B Worlds would, to the bit, and render_many renders
each pose as StereoCameras.render does; the fine clearance table and the halving paths against their
plain definitions. (tests/test_world.py runs World's own tests on a Robots robot too.)"""
import math

import numpy as np
import pytest
from helpers import clearance, reference_render

import navmem
from navmem import World
from navmem_lab.batched import OPEN_REACH, Robots, halving_paths, open_radii, render_many


def step_both(robots, worlds, actions, t=None):
    """Step the robots at once and each World on its own with the same actions; check that robot k
    did what World k did, to the bit (its distance within 1e-15 m). Returns the robots' RobotSteps."""
    steps = robots.step(actions)
    for k, world in enumerate(worlds):
        one = world.step(int(actions[k]))
        assert tuple(steps.poses[k]) == tuple(one.pose), (t, k)
        assert tuple(steps.contacts[k]) == one.contacts and steps.class_of_contact[k] == one.class_of_contact
        assert steps.blocked[k] == one.blocked and steps.rotation[k] == one.rotation
        assert steps.distance[k] == pytest.approx(one.distance, abs=1e-15)
    return steps


@pytest.mark.parametrize("map_name", sorted(navmem.bundled_maps()))
def test_robots_step_as_many_worlds_do_to_the_bit(map_name):
    """B robots stepped at once against B Worlds stepped one by one: the same poses, contacts and
    blocked moves, to the bit, step after step (half the actions forward, so walls are met often)."""
    robots = Robots(map_name, 24, seed=5)
    worlds = [World(map_name, pose=p) for p in robots.poses]
    rng = np.random.default_rng(0)
    blocked = 0
    for _ in range(150):
        a = rng.integers(len(navmem.ACTIONS), size=24)
        a[rng.random(24) < 0.5] = 0
        steps = step_both(robots, worlds, a)
        blocked += int(steps.blocked.sum())
    assert blocked > 100                            # the walls were met, many times
    with pytest.raises(navmem.NavmemError, match=r"Robots.step takes \(24,\) action indices"):
        robots.step(np.zeros(5, int))


def _poses_by_clearance(map_name, n_each, seed=0):
    """Random free poses of a map in three bands of clearance: touching a wall (< 1 mm), within the
    contact margin but not touching, and farther than 5 cm from every wall."""
    world = World(map_name, seed=seed)
    bands = {"touching": [], "margin": [], "free": []}
    while min(len(b) for b in bands.values()) < n_each:
        pose = world.random_pose()
        gap = clearance(world.map, pose.x, pose.y) - world.robot.radius
        if gap < 0.001:
            band = "touching"
        elif 0.002 < gap < world.robot.contact_margin - 0.002:
            band = "margin"
        elif gap > 0.05:
            band = "free"
        else:
            continue
        if len(bands[band]) < n_each:
            bands[band].append(pose)
    return bands


def test_a_batch_of_robots_some_against_walls_some_free_steps_as_worlds_do():
    """Robots pushed against walls (blocked: the halvings and the slide), robots within the contact
    margin and robots far from every wall, in one batch, every action: as many Worlds, to the bit."""
    rng = np.random.default_rng(2)
    poses = []
    for band in _poses_by_clearance("paper", 8, seed=1).values():
        poses += band
    robots = Robots("paper", len(poses), seed=0, poses=poses)
    worlds = [World("paper", pose=p) for p in poses]
    kinds = set()
    for t in range(40):
        a = rng.integers(len(navmem.ACTIONS), size=len(poses)) if t else np.zeros(len(poses), int)
        steps = step_both(robots, worlds, a, t)
        kinds.update(zip(steps.blocked.tolist(), (steps.class_of_contact != navmem.NO_CONTACT).tolist()))
    assert kinds == {(True, True), (False, True), (False, False)}      # every case met, in the same batches


@pytest.mark.parametrize("map_name", ["paper", "tmaze", "maze"])
def test_the_fine_clearance_table_never_calls_a_point_clear_that_is_not(map_name):
    robots = Robots(map_name, 1, seed=0)
    w, r = robots.world, robots.robot.radius
    reach = r + robots.robot.contact_margin
    rng = np.random.default_rng(4)
    x = rng.uniform(0, w.map.width, 20000)
    y = rng.uniform(0, w.map.height, 20000)
    free = np.array([w.is_free(a, b) for a, b in zip(x, y)])
    x, y = x[free], y[free]
    near = robots.clearance_classes(x, y)
    for a, b, k in zip(x, y, near):
        if k == 0:
            assert w.is_clear(a, b, reach)
        if k <= 1:
            assert w.is_clear(a, b, r)
    truly_far = np.array([w.is_clear(a, b, reach) for a, b in zip(x, y)])
    assert (near == 0).sum() > 0.9 * truly_far.sum()                 # and it says so of most of them


def test_the_halving_paths_are_where_ten_halvings_go():
    mids, answers = halving_paths()
    rng = np.random.default_rng(0)
    for _ in range(300):
        clear = rng.random(1025) < rng.random()          # any answers at all, monotone or not
        lo, hi, asked, said = 0.0, 1.0, [], []
        for _ in range(10):
            mid = (lo + hi) / 2
            asked.append(mid)
            said.append(bool(clear[round(mid * 1024)]))
            lo, hi = (mid, hi) if said[-1] else (lo, mid)
        k = round(lo * 1024)
        assert mids[k].tolist() == asked and answers[k].tolist() == said


@pytest.mark.parametrize("name", ["paper", "paper-painted"])
def test_rendering_many_poses_at_once_gives_each_one_s_images(name):
    world = World(name, seed=10)
    poses = [world.random_pose() for _ in range(7)] + [(2.7, 4.0 + 0.151, -math.pi / 2)]
    many = render_many(world.cameras, poses)
    for pose, view in zip(poses, many):
        ref = reference_render(world.cameras, pose)
        assert (view.left == ref[0]).all() and (view.right == ref[1]).all()
        assert (view.depth_left == ref[2]).all() and (view.depth_right == ref[3]).all()
    assert [len(render_many(world.cameras, poses[:1]))] == [1]


def _open_radii_all_pairs(grid, cell):
    """The obvious definition: the least gap between a free cell's square and every wall cell's square."""
    grid = np.asarray(grid, bool)
    out = np.zeros(grid.shape)
    walls = np.argwhere(grid)
    for y, x in np.argwhere(~grid):
        gaps = np.maximum(np.abs(walls - (y, x)) - 1, 0)
        out[y, x] = np.sqrt((gaps ** 2).sum(axis=1)).min() * cell - 1e-9 if len(walls) else np.inf
    return out


@pytest.mark.parametrize("name", ["paper", "tmaze"])
def test_open_radii_are_the_all_pairs_gaps_capped_at_their_reach(name):
    m = navmem.load_map(name)
    cap = OPEN_REACH * m.settings.cell_size - 1e-9
    assert np.allclose(open_radii(m.grid, m.settings.cell_size),
                       np.minimum(_open_radii_all_pairs(m.grid, m.settings.cell_size), cap), rtol=0, atol=1e-12)
    rng = np.random.default_rng(3)                   # open rooms: far from every wall, the cap holds
    grid = rng.random((30, 40)) < 0.02
    got = open_radii(grid, 0.2)
    want = np.minimum(_open_radii_all_pairs(grid, 0.2), OPEN_REACH * 0.2 - 1e-9)
    assert (want == OPEN_REACH * 0.2 - 1e-9).any() and np.allclose(got, want, rtol=0, atol=1e-12)
