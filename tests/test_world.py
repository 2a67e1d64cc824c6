"""World and robot: differential drive, collisions, contact sensors, seeds."""
import math

import numpy as np
import pytest
from helpers import clearance
from properties import given, settings, st

import navmem
from navmem import Pose, World, class_of_contact, differential_drive, integrate_pose
from navmem_lab.batched import Robots


def test_differential_drive_by_hand():
    assert differential_drive(0.3, 0.3, 0.25) == (0.3, 0.0)
    assert differential_drive(-0.15, 0.15, 0.25) == pytest.approx((0.0, 1.2))
    assert differential_drive(0.3, 0.15, 0.25) == pytest.approx((0.225, -0.6))


@pytest.mark.parametrize("v, omega", [(0.3, 0.0), (0.225, 0.6), (0.225, -0.6), (0.0, 1.2), (-0.15, 0.0)])
def test_integrate_pose_matches_many_small_euler_steps(v, omega):
    start = Pose(1.0, 2.0, 0.7)
    x, y, th = start
    n = 20000
    for _ in range(n):
        x += v * math.cos(th) * 0.1 / n
        y += v * math.sin(th) * 0.1 / n
        th += omega * 0.1 / n
    end = integrate_pose(start, v, omega, 0.1)
    assert (end.x, end.y) == pytest.approx((x, y), abs=1e-6)
    assert end.theta == pytest.approx(th, abs=1e-9)


def test_class_of_contact_table():
    assert class_of_contact(False, False, False, False) == 5
    assert class_of_contact(True, False, False, False) == 6
    assert class_of_contact(False, False, True, False) == 7
    assert class_of_contact(False, False, False, True) == 8
    assert class_of_contact(False, True, False, False) == 9
    for bits in np.ndindex(2, 2, 2, 2):
        if sum(bits) > 1:
            assert class_of_contact(*map(bool, bits)) == 10
    assert set(navmem.CONTACT_CLASSES) == set(range(5, 11))


class OneOfRobots:
    """World's interface over navmem_lab.batched.Robots: robot 0 of three is the one tested (the other two are
    elsewhere on the map), so that the one-robot tests check the vectorised physics as well."""

    def __init__(self, map, seed=None, pose=None):
        self.robots = Robots(map, 3, seed=seed)
        self.map, self.robot = self.robots.map, self.robots.robot
        self.world = self.robots.world
        self.reset(pose)

    @property
    def pose(self):
        return Pose(*(float(v) for v in self.robots.poses[0]))

    def reset(self, pose=None):
        self.robots.reset([pose if pose is not None else self.world.random_pose()], which=[0])
        return self.pose

    def random_pose(self, rng=None, region=None):
        return self.world.random_pose(region, rng)

    def step(self, action):
        s = self.robots.step(np.array([self.world.action_index(action), 0, 3]))
        return navmem.Step(self.pose, float(s.rotation[0]), float(s.distance[0]), bool(s.blocked[0]),
                           tuple(bool(c) for c in s.contacts[0]), int(s.class_of_contact[0]))

    def contacts(self):
        return tuple(bool(c) for c in self.robots.contacts()[0])

    @property
    def class_of_contact(self):
        return class_of_contact(*self.contacts())


BOTH = pytest.mark.parametrize("make", [World, OneOfRobots], ids=["World", "Robots"])


def corridor_world(make=World):
    """Robot in corridor 6 of the paper's map (an east-west corridor, walls at y = 4.0 and 5.0 m)."""
    m = navmem.load_map("paper")
    reg = m.region(6)
    assert reg.tile == "─" and reg.centre == pytest.approx((2.7, 4.5))
    return make(m, pose=(2.7, 4.5, 0.0))


@BOTH
def test_contact_sensors_by_side(make):
    world = corridor_world(make)
    r = world.robot.radius
    assert world.contacts() == (False, False, False, False)
    world.reset((2.7, 4.0 + r + 0.005, 0.0))          # south wall, robot facing east: on its right
    assert world.contacts() == (False, False, False, True) and world.class_of_contact == 8
    world.reset((2.7, 5.0 - r - 0.005, 0.0))          # north wall: on its left
    assert world.contacts() == (False, False, True, False) and world.class_of_contact == 7
    world.reset((2.7, 5.0 - r - 0.005, math.pi / 2))  # facing the north wall
    assert world.class_of_contact == 6
    world.reset((2.7, 5.0 - r - 0.005, -math.pi / 2))  # backing onto it
    assert world.class_of_contact == 9
    world.reset((2.7, 4.0 + r + 0.02, 0.0))           # 2 cm off: beyond the 1 cm margin
    assert world.class_of_contact == 5


@BOTH
def test_driving_into_a_wall_stops_at_it_and_feels_it(make):
    world = corridor_world(make)
    world.reset((2.7, 4.5, math.pi / 2))              # facing north, the wall 0.5 m ahead
    steps = [world.step("forward") for _ in range(40)]
    assert steps[0].blocked is False and steps[-1].blocked is True
    assert steps[-1].class_of_contact == 6 and steps[-1].contacts[0]
    assert steps[-1].distance < 1e-3
    gap = 5.0 - world.pose.y - world.robot.radius
    assert 0 <= gap < world.robot.contact_margin
    turned = world.step("spin_right")                  # turning against a wall still turns
    assert turned.rotation == pytest.approx(-0.12)
    assert _heading_change(world.pose.theta, math.pi / 2) == pytest.approx(-0.12)


def _heading_change(after, before):
    return (after - before + math.pi) % (2 * math.pi) - math.pi


@BOTH
def test_rotation_of_every_step_is_reported(make):
    world = corridor_world(make)
    total = 0.0
    for name in ["spin_left"] * 13 + ["curve_left", "curve_right", "forward", "back", "spin_right"]:
        before = world.pose.theta
        step = world.step(name)
        assert step.rotation == pytest.approx(_heading_change(step.pose.theta, before), abs=1e-12)
        total += step.rotation
    assert total == pytest.approx(13 * 0.12 + 0.06 - 0.06 - 0.12)


def test_true_region_of_a_pose():
    world = corridor_world()
    assert world.region.label == "6" and world.region.kind == "corridor"
    world.reset((4.5, 4.5, 0.0))
    assert world.region.label == "5" and world.region.kind == "four_way"


@pytest.mark.parametrize("pose, words", [
    ((0.1, 0.1, 0.0), "inside a wall or closer than the robot's radius"),
    ((2.7, 4.05, 0.0), "inside a wall or closer than the robot's radius"),
    ((100.0, 4.5, 0.0), "inside a wall"),
    ((float("nan"), 4.5, 0.0), "not finite"),
])
def test_bad_poses_are_refused(pose, words):
    with pytest.raises(navmem.NavmemError, match=words):
        corridor_world().reset(pose)


def test_bad_actions_are_refused_with_the_names():
    world = corridor_world()
    with pytest.raises(navmem.NavmemError, match="unknown action 'jump'; the actions are forward, curve_left"):
        world.step("jump")
    with pytest.raises(navmem.NavmemError, match="nor an index 0..5"):
        world.step(6)
    assert world.step(0).pose == world.pose


@pytest.mark.parametrize("kwargs, words", [
    ({"radius": 0.0}, "RobotSettings.radius = 0.0 is out of range"),
    ({"dt": -1}, "RobotSettings.dt = -1 is out of range"),
    ({"contact_margin": 1.0}, "RobotSettings.contact_margin = 1.0 is out of range"),
])
def test_robot_settings_out_of_range(kwargs, words):
    with pytest.raises(navmem.NavmemError, match=words):
        navmem.RobotSettings(**kwargs)


def test_robot_must_fit_and_steps_must_be_short():
    with pytest.raises(navmem.NavmemError, match="does not fit the corridors"):
        World("loop", robot=navmem.RobotSettings(radius=0.5))
    with pytest.raises(navmem.NavmemError, match="must move less than half a cell"):
        World("loop", robot=navmem.RobotSettings(dt=0.5))


def test_seed_reproduces_and_differs():
    a, b, c = World("paper", seed=3), World("paper", seed=3), World("paper", seed=4)
    assert a.pose == b.pose != c.pose
    assert [a.random_pose() for _ in range(5)] == [b.random_pose() for _ in range(5)]


def test_random_poses_are_free_and_in_the_asked_region():
    world = World("paper", seed=0)
    for _ in range(200):
        p = world.random_pose(region=14)
        assert world.map.region_at(p.x, p.y).label == "14"
        assert clearance(world.map, p.x, p.y) >= world.robot.radius


runs = st.lists(st.tuples(st.integers(0, len(navmem.ACTIONS) - 1), st.integers(1, 40)), min_size=1, max_size=25)


@BOTH
@settings(max_examples=25, deadline=None)           # x 2: World and Robots
@given(seed=st.integers(0, 10_000), map_name=st.sampled_from(sorted(navmem.bundled_maps())), runs=runs)
def test_the_robot_never_enters_a_wall(make, seed, map_name, runs):
    world = make(map_name, seed=seed)
    r = world.robot.radius
    for action, repeat in runs:
        for _ in range(repeat):
            step = world.step(action)
            assert clearance(world.map, step.pose.x, step.pose.y) >= r - 1e-12
            assert step.class_of_contact == class_of_contact(*step.contacts)


def reference_contacts(world, n=3600):
    """Sensors by a dense ring of probes and the whole-grid clearance (slow and obvious)."""
    x, y, th = world.pose
    reach = world.robot.radius + world.robot.contact_margin
    fired = [False] * 4
    for k in range(n):
        a = -math.pi + (k + 0.5) * 2 * math.pi / n           # bearing relative to the heading
        if world.map.is_wall(x + reach * math.cos(th + a), y + reach * math.sin(th + a)):
            quarter = 0 if abs(a) < math.pi / 4 else 1 if abs(a) > 3 * math.pi / 4 else 2 if a > 0 else 3
            fired[quarter] = True
    return tuple(fired)


@BOTH
def test_a_wall_across_two_quarters_fires_both_sensors(make):
    world = make("paper", pose=(2.7, 4.845, math.radians(50)))   # the north wall 8 mm off, ahead-left
    assert world.contacts() == (True, False, True, False) and world.class_of_contact == 10


@BOTH
def test_contact_sensors_match_a_dense_reference_near_walls(make):
    world = make("paper", seed=5)
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 300:
        p = world.random_pose(rng=rng)
        if clearance(world.map, p.x, p.y) > world.robot.radius + world.robot.contact_margin:
            continue                                    # keep the poses that touch something
        world.reset(p)
        assert world.contacts() == reference_contacts(world), p
        checked += 1


def test_a_pose_must_be_three_numbers():
    with pytest.raises(navmem.NavmemError, match=r"a pose is three numbers \(x \[m\], y \[m\], theta \[rad\]\)"):
        corridor_world().reset((1, 2))


@BOTH
def test_a_slanting_move_into_a_wall_slides_along_it(make):
    world = corridor_world(make)
    world.reset((2.7, 5.0 - world.robot.radius - 0.001, math.radians(45)))   # at the north wall, heading NE
    x0 = world.pose.x
    step = world.step("forward")
    assert step.blocked and world.pose.x > x0 + 0.02                 # most of the 3 cm eastward share survives
    assert 5.0 - world.pose.y >= world.robot.radius                  # and no deeper into the wall




def test_a_large_map_builds_its_world_in_memory_of_the_grids_size():
    import tracemalloc
    rows = ["F" + "-" * 38 + "7"] + ["|" + "." * 38 + "|"] * 8 + ["L" + "-" * 38 + "J"]    # a loop of 96 tiles
    m = navmem.parse_map("layout:\n" + "\n".join(rows) + "\n")
    tracemalloc.start()
    navmem.World(m, seed=0)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 60e6, f"{peak / 1e6:.0f} MB for a {m.grid.shape} grid"





def _disk_is_clear(grid, cell, x, y, r):
    """The slow obvious is_clear: False when a cell the disk's bounding box reaches is off the grid,
    or when any wall cell of the whole grid is nearer than r to (x, y)."""
    h, w = grid.shape
    if math.floor((y - r) / cell) < 0 or math.floor((x - r) / cell) < 0 \
            or math.floor((y + r) / cell) >= h or math.floor((x + r) / cell) >= w:
        return False
    iy, ix = np.nonzero(grid)
    dx = np.maximum(np.maximum(ix * cell - x, x - (ix + 1) * cell), 0.0)
    dy = np.maximum(np.maximum(iy * cell - y, y - (iy + 1) * cell), 0.0)
    return bool((dx * dx + dy * dy >= r * r).all())


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_is_clear_agrees_with_every_wall_cell_checked(name):
    """World.is_clear, which checks only the cells near the disk: on random points all over the grid, off
    it, on grid lines and a hair beside them, with the robot's radius, the contact sensors' reach and
    random radii, it says what checking every wall cell says."""
    world, rng = World(name, seed=0), np.random.default_rng(3)
    grid, c = world.map.grid, world.map.settings.cell_size
    h, w = grid.shape
    reach = world.robot.radius + world.robot.contact_margin
    for k in range(3000):
        x, y = rng.uniform(-0.3, w * c + 0.3), rng.uniform(-0.3, h * c + 0.3)
        if k % 3 == 0:
            x, y = round(x / c) * c + rng.choice([0.0, 1e-12, -1e-12]), round(y / c) * c
        for r in (world.robot.radius, reach, rng.uniform(0.01, 0.9)):
            assert world.is_clear(x, y, r) == _disk_is_clear(grid, c, x, y, r), (x, y, r)
