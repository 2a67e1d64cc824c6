"""Stereo cameras: the vectorised raycaster against a plain per-ray reference, and the images."""
import hashlib
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import bilinear_weights, matrix_reduce, reference_render, triangle_reduce

import navmem
from navmem import CameraSettings, StereoCameras, World, cast_rays, split_rgb


def reference_ray(grid, cell, ox, oy, dx, dy):
    """One ray, one cell at a time (Amanatides and Woo's grid walk): the obvious, slow raycaster."""
    ix, iy = math.floor(ox / cell), math.floor(oy / cell)
    step_x, step_y = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    next_x = ((ix + (dx > 0)) * cell - ox) / dx if dx else math.inf
    next_y = ((iy + (dy > 0)) * cell - oy) / dy if dy else math.inf
    delta_x = cell / abs(dx) if dx else math.inf
    delta_y = cell / abs(dy) if dy else math.inf
    while True:
        if next_x < next_y:
            t, ix, next_x, side = next_x, ix + step_x, next_x + delta_x, 0
        else:
            t, iy, next_y, side = next_y, iy + step_y, next_y + delta_y, 1
        if grid[iy][ix]:
            return t, ix, iy, side


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_raycaster_matches_the_per_ray_reference(name):
    world = World(name, seed=11)
    cams = world.cameras
    grid = world.map.grid.tolist()
    cell = world.map.settings.cell_size
    checked = 0
    for _ in range(150):
        ox, oy, dx, dy = cams.rays(world.random_pose())
        hits = cast_rays(world.map.grid, cell, ox, oy, dx, dy)
        for k in range(0, len(dx), 3):
            t, ix, iy, side = reference_ray(grid, cell, ox[k], oy[k], dx[k], dy[k])
            assert (hits.ix[k], hits.iy[k], hits.side[k]) == (ix, iy, side)
            assert hits.distance[k] == pytest.approx(t, rel=1e-9, abs=1e-12)
            checked += 1
    assert checked == 150 * 67


def test_axis_aligned_rays_and_a_ray_along_a_grid_line():
    m = navmem.load_map("loop")
    cell = m.settings.cell_size
    grid = m.grid.tolist()
    ox, oy = np.array([0.9, 0.9, 0.9, 0.9, 1.0]), np.array([2.7, 2.7, 2.7, 2.7, 2.7])
    dx, dy = np.array([1.0, -1.0, 0.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, -1.0, 1.0])
    hits = cast_rays(m.grid, cell, ox, oy, dx, dy)
    for k in range(5):
        t, ix, iy, side = reference_ray(grid, cell, ox[k], oy[k], dx[k], dy[k])
        assert (hits.ix[k], hits.iy[k], hits.side[k]) == (ix, iy, side)
        assert hits.distance[k] == pytest.approx(t)
    assert hits.distance[:2] == pytest.approx([0.5, 0.5])     # the corridor's walls, 0.5 m either side


def test_depth_is_perpendicular_no_fisheye():
    m = navmem.load_map("paper")
    x, y = m.region(1).centre                   # curve └: its west wall is 0.5 m from the centre
    narrow = CameraSettings(fov=math.radians(60))    # at 90 degrees the edge columns see the side walls
    view = World(m, pose=(x, y, math.pi), camera=narrow).see()
    assert view.depth_left == pytest.approx(np.full(100, 0.5))
    assert view.depth_right == pytest.approx(np.full(100, 0.5))


def test_right_image_is_the_left_shifted_by_the_disparity():
    m = navmem.load_map("paper")
    x, y = m.region(1).centre
    view = World(m, pose=(x, y, math.pi)).see()
    s = CameraSettings()
    expected = s.focal_px * s.baseline / 0.5                  # d = f B / Z = 17.3 px
    rows = slice(0, int(s.horizon + s.focal_px * s.camera_height / 0.5) - 1)   # the wall 0.5 m ahead
    left, right = view.left[rows].astype(float), view.right[rows].astype(float)
    cost = [np.abs(left[:, d:] - right[:, :100 - d]).mean() for d in range(40)]
    assert abs(int(np.argmin(cost)) - expected) <= 1


def test_images_have_floor_below_and_ceiling_above():
    level = CameraSettings(camera_height=0.25, tilt=0.0)        # level cameras see both
    world = World("paper", pose=(4.5, 4.5, math.pi / 2), camera=level)
    view = world.see()
    for img in (view.left, view.right):
        assert img.shape == (100, 100, 3) and img.dtype == np.uint8 and img.flags.c_contiguous
        top, bottom = img[0].astype(int), img[-1].astype(int)
        assert (np.abs(top - top[0]) == 0).all() and (np.abs(bottom - bottom[0]) == 0).all()
        assert top[0].sum() > bottom[0].sum()                  # a light ceiling, a dark floor


def test_each_region_paints_its_walls_in_its_palette():
    text = navmem.bundled_maps()["paper-painted"].read_text(encoding="utf-8")
    pose = (2.7, 4.5, math.pi / 2)                               # in corridor 6, facing its north wall
    colours = {}
    for palette in ("brick", "sky"):
        cams = StereoCameras(navmem.parse_map(text + f"palettes:\n* stone\n6 {palette}\n"))
        img = cams.render(pose).left
        texture = np.concatenate([navmem.wall_texture(palette, side).reshape(-1, 3) for side in (0, 1)])
        known = {tuple(c) for c in texture}
        wall = img[12:58].reshape(-1, 3)              # the wall 0.5 m ahead: rows 10..60 of the level cameras
        assert all(tuple(c) in known for c in wall), palette
        colours[palette] = wall
    assert (colours["brick"] != colours["sky"]).any()


def test_same_pose_same_images_and_the_texture_is_the_same_in_another_process():
    a = World("paper", pose=(4.5, 4.5, 0.3)).see()
    b = World("paper", pose=(4.5, 4.5, 0.3)).see()
    assert (a.left == b.left).all() and (a.right == b.right).all()
    code = "import hashlib, navmem; print(hashlib.sha256(navmem.wall_texture('brick').tobytes()).hexdigest())"
    env = dict(os.environ, PYTHONPATH=str(Path(navmem.__file__).resolve().parent))
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env).stdout.strip()
    assert other == hashlib.sha256(navmem.wall_texture("brick").tobytes()).hexdigest()


def test_reduction_to_ten_by_ten_and_rgb_split():
    img = np.zeros((100, 100, 3), np.uint8)
    img[:, :50] = (200, 0, 0)
    img[:, 50:] = (0, 0, 200)
    cams = StereoCameras(navmem.load_map("loop"))
    small = cams.reduce(img)
    assert small.shape == (10, 10, 3) and small.dtype == np.uint8
    assert (small[:, :4] == (200, 0, 0)).all() and (small[:, 6:] == (0, 0, 200)).all()
    assert (cams.reduce(np.full((100, 100, 3), 77, np.uint8)) == 77).all()
    with pytest.raises(navmem.NavmemError, match=r"reduce expects \(H, W, 3\) uint8 RGB images .*not float64"):
        cams.reduce(img / 255.0)
    r, g, b = split_rgb(small)
    assert r.shape == (10, 10) and (r == small[..., 0]).all() and (g == 0).all() and (b == small[..., 2]).all()


@pytest.mark.parametrize("kwargs, words", [
    ({"width": 0}, "CameraSettings.width = 0 is out of range"),
    ({"fov": math.radians(200)}, "CameraSettings.fov"),
    ({"baseline": -0.1}, "CameraSettings.baseline = -0.1 is out of range"),
    ({"reduced": 0}, "CameraSettings.reduced = 0 is out of range"),
])
def test_camera_settings_out_of_range(kwargs, words):
    with pytest.raises(navmem.NavmemError, match=words):
        CameraSettings(**kwargs)


def test_the_floor_ahead_has_the_colour_of_the_robots_region():
    text = navmem.bundled_maps()["paper-painted"].read_text(encoding="utf-8")
    angle = {"E": 0.0, "N": math.pi / 2, "W": math.pi, "S": -math.pi / 2}
    plain = StereoCameras(navmem.parse_map(text + "palettes:\n* stone\n"))
    for label in ("5", "6", "16"):
        own = StereoCameras(navmem.parse_map(text + f"palettes:\n* stone\n{label} brick\n"))
        reg = own.map.region(label)
        others = [n.label for n in own.map.neighbours(reg).values()]
        other = StereoCameras(navmem.parse_map(text + "palettes:\n* stone\n"
                                               + "".join(f"{n} brick\n" for n in others)))
        for side in reg.openings:
            pose = (*reg.centre, angle[side])
            bottom = [c.render(pose).left[-1] for c in (plain, own, other)]
            # The bottom row sees the floor 0.43 m ahead: still the region's own tile.
            assert (bottom[1] != bottom[0]).any(), (label, side)
            assert (bottom[2] == bottom[0]).all(), (label, side)


def test_the_repl_shows_what_you_hold():
    world = World("paper", pose=(4.5, 4.5, math.pi / 2))
    view = world.see()
    assert repr(view).startswith("StereoView(left and right 100x100 RGB, depth ")
    assert repr(world) == "World('paper', pose=(4.50 m, 4.50 m, 90.0 deg), region='5', contact=5)"
    assert repr(world.cameras).startswith("StereoCameras(100x100 px, fov 90 deg, baseline 0.1 m")
    for obj in (world, world.map, view):
        png = obj._repr_png_()
        assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_tilted_cameras_move_the_horizon_up_and_see_the_floor_near():
    assert CameraSettings().horizon == 50.0                     # level by default: the middle row
    s = CameraSettings(fov=math.radians(60), tilt=math.radians(25))   # 0.1 m high, looking 25 degrees down
    assert math.isclose(s.horizon, 50 - 86.60254 * 0.46631, abs_tol=1e-3)    # row 9.62
    cams = StereoCameras(navmem.load_map("paper"), s)
    # The bottom row's centre looks down at (99.5 - 50) / f + tan(25 deg) = 1.03789:
    # it meets the floor 0.1 / 1.03789 = 0.0963 m ahead, under the robot's front.
    assert math.isclose(float(cams._sky_dist[-1, 0]), 0.0963, abs_tol=1e-4)
    level = StereoCameras(navmem.load_map("paper"), CameraSettings(fov=math.radians(60), camera_height=0.25))
    assert math.isclose(float(level._sky_dist[-1, 0]), 0.25 / 0.57158, rel_tol=1e-4)   # 0.437 m
    with pytest.raises(navmem.NavmemError, match="tilt"):
        CameraSettings(tilt=math.radians(60))


def brute_force_depths(grid, cell, ox, oy, dx, dy, eps=1e-9):
    """The first wall along each ray by testing the ray against every wall cell's box (slabs).

    Obvious and slow: no grid walk at all. A ray that only grazes a wall (along a grid line, or
    through a corner between two walls) may be called a hit or not within float rounding; so two
    answers per ray: ``touch``, where it first comes within eps of a wall cell, and ``enter``,
    where it first goes eps deep into one. A sound raycaster returns a depth between the two;
    for all but grazing rays they are the same to 1e-8 m. Only wall cells next to a free cell
    are tested (a ray from free space meets one of them first).
    """
    wall = np.asarray(grid, bool)
    free = np.pad(~wall, 1)
    near_free = np.zeros_like(wall)
    for sy in (-1, 0, 1):
        for sx in (-1, 0, 1):
            near_free |= free[1 + sy:1 + sy + wall.shape[0], 1 + sx:1 + sx + wall.shape[1]]
    iy, ix = np.nonzero(wall & near_free)
    x0, y0 = ix * cell, iy * cell
    rays = [np.asarray(v, float) for v in (ox, oy, dx, dy)]
    if len(rays[0]) > 1000:                         # in chunks of rays, to stay in the cache
        parts = [brute_force_depths(grid, cell, *(v[k:k + 1000] for v in rays), eps=eps)
                 for k in range(0, len(rays[0]), 1000)]
        return [np.concatenate(p) for p in zip(*parts)]
    o = [v[:, None] for v in rays]
    answers = []
    for grow in (eps, -eps):                        # the box widened (touch), then narrowed (enter)
        lo, hi = np.zeros((len(o[0]), len(ix))), np.full((len(o[0]), len(ix)), np.inf)
        for p, d, a in ((o[0], o[2], x0), (o[1], o[3], y0)):
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (a - grow - p) / d, (a + cell + grow - p) / d
            inside = (p >= a - grow) & (p <= a + cell + grow)   # a ray parallel to the slab
            t1 = np.where(d == 0, np.where(inside, -np.inf, np.inf), t1)    # outside: never in the slab
            t2 = np.where(d == 0, np.inf, t2)
            lo, hi = np.maximum(lo, np.minimum(t1, t2)), np.minimum(hi, np.maximum(t1, t2))
        answers.append(np.where(lo <= hi, lo, np.inf).min(axis=1))
    return answers


def _lattice_on_grid_lines(m, step=0.05):
    """Every point (x, y) every ``step`` [m] along the grid lines of a map: x or y on a line."""
    cell = m.settings.cell_size
    xs = [round(k * step, 6) for k in range(1, round(m.width / step))]
    ys = [round(k * step, 6) for k in range(1, round(m.height / step))]
    on_line = lambda v: abs(v / cell - round(v / cell)) < 1e-9
    return [(x, y) for x in xs for y in ys if on_line(x) or on_line(y)]


def _check_hits(m, hits, ox, oy, dx, dy):
    """Every ray hit a wall cell on the grid, at a distance >= 0, at a point on that cell's border."""
    cell = m.settings.cell_size
    assert (hits.distance >= 0).all()
    assert ((0 <= hits.ix) & (hits.ix < m.grid.shape[1]) & (0 <= hits.iy) & (hits.iy < m.grid.shape[0])).all()
    assert m.grid[hits.iy, hits.ix].all()
    hx, hy = ox + hits.distance * dx, oy + hits.distance * dy
    gap = np.maximum(np.abs(hx - (hits.ix + 0.5) * cell), np.abs(hy - (hits.iy + 0.5) * cell)) - cell / 2
    assert np.abs(gap).max() < 1e-9


HEADINGS_45 = [k * math.pi / 4 for k in range(-4, 5)]        # every 45 degrees, both -pi and pi


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_rays_from_every_grid_line_point_along_the_axes_and_diagonals(name):
    """Every lattice pose on a grid line (every 0.05 m) where the robot fits, headings every 45
    degrees, odd and even image widths; the columns at the edges and the middle (where a ray runs
    exactly along an axis or a diagonal): no negative distance, every hit a wall cell on the grid."""
    m = navmem.load_map(name)
    world = World(m, seed=0)
    x, y = np.array([p for p in _lattice_on_grid_lines(m) if world.is_free(*p)]).T
    for width in (100, 101):
        cams = StereoCameras(m, CameraSettings(width=width, height=8, reduced=4))
        cols = np.r_[0, width // 2 - 1, width // 2, width // 2 + 1, width - 1]
        cols = np.concatenate([cols, cols + width])                   # both cameras
        for th in HEADINGS_45:
            ox0, oy0, dx, dy = (v[cols] for v in cams.rays((0.0, 0.0, th)))
            # The same numbers as cams.rays((x, y, th)): x + (side * rx), y + (side * ry).
            ox, oy = (x[:, None] + ox0).ravel(), (y[:, None] + oy0).ravel()
            dx, dy = np.tile(dx, len(x)), np.tile(dy, len(x))
            _check_hits(m, cast_rays(m.grid, m.settings.cell_size, ox, oy, dx, dy), ox, oy, dx, dy)


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_rays_from_grid_lines_equal_the_brute_force_reference(name):
    """Whole images from lattice poses on grid lines (a seeded sample of them, a fifth at grid
    vertices), headings every 45 degrees, odd and even widths: no error, and the depth of every
    column equal to the brute-force reference."""
    m = navmem.load_map(name)
    world = World(m, seed=0)
    cell = m.settings.cell_size
    points = [p for p in _lattice_on_grid_lines(m) if world.is_free(*p)]
    rng = np.random.default_rng(15)
    vertices = [p for p in points if all(abs(v / cell - round(v / cell)) < 1e-9 for v in p)]
    sample = [points[k] for k in rng.choice(len(points), 16, replace=False)]
    sample += [vertices[k] for k in rng.choice(len(vertices), 4, replace=False)]
    grazing = total = 0
    for width in (100, 101):
        cams = StereoCameras(m, CameraSettings(width=width, height=8, reduced=4))
        rays = [cams.rays((x, y, th)) for x, y in sample for th in HEADINGS_45]
        ox, oy, dx, dy = (np.concatenate(r) for r in zip(*rays))
        hits = cast_rays(m.grid, cell, ox, oy, dx, dy)
        _check_hits(m, hits, ox, oy, dx, dy)
        touch, enter = brute_force_depths(m.grid, cell, ox, oy, dx, dy)
        assert (hits.distance >= touch - 1e-9).all() and (hits.distance <= enter + 1e-9).all()
        grazing += int((enter - touch > 1e-8).sum())
        total += len(dx)
        for x, y in sample:                                          # the whole render, as the robot sees
            for th in HEADINGS_45:
                view = cams.render((x, y, th))
                assert view.depth_left.min() >= 0 and view.depth_right.min() >= 0
    assert grazing < 0.05 * total          # for nearly every ray the reference has one answer


def test_a_ray_exactly_through_a_grid_vertex_hits_the_wall_cell_diagonally_ahead():
    """Found by the maze's lattice sample: each family of grid lines rounded the vertex (6.8, 4.0)
    to the free cell beside the wall, so the ray went on to 1.2 m."""
    m = navmem.load_map("maze")
    hits = cast_rays(m.grid, m.settings.cell_size, np.array([5.8]), np.array([4.25]), np.array([1.0]), np.array([-0.25]))
    assert (hits.distance[0], hits.ix[0], hits.iy[0]) == (pytest.approx(1.0), 34, 19)


def test_the_raycaster_bug_of_issue_15():
    """A ray from a grid line at a heading of exactly pi: it had a negative distance, or fell off the grid."""
    m = navmem.load_map("paper")
    a = np.linspace(-math.pi, math.pi, 72, endpoint=False)
    hits = cast_rays(m.grid, m.settings.cell_size, np.full(72, 4.3), np.full(72, 6.8), np.cos(a), np.sin(a))
    assert hits.distance.min() == pytest.approx(0.3)              # the wall 0.3 m away, not -7.25 m
    view = World(m, camera=CameraSettings(width=101), pose=(7.9, 6.75, math.pi)).see()   # raised IndexError
    assert view.depth_left.min() > 0


@pytest.mark.parametrize("name", sorted(navmem.bundled_maps()))
def test_a_few_rays_one_at_a_time_hit_what_the_vectorised_caster_hits_to_the_bit(name):
    """cast_rays takes up to 8 rays one at a time in plain Python (_first_wall_of_one): from lattice
    poses on grid lines and at grid vertices, headings every 45 degrees and random ones, and the rays
    of issue 15 (a heading of exactly pi from a grid line), every field equal to the bit to what the
    numpy caster gives the same rays in one call of more than 8."""
    m = navmem.load_map(name)
    world, cell, rng = World(m, seed=0), m.settings.cell_size, np.random.default_rng(8)
    points = [p for p in _lattice_on_grid_lines(m) if world.is_free(*p)]
    sample = [points[k] for k in rng.choice(len(points), 40, replace=False)]
    sample += [world.random_pose()[:2] for _ in range(40)] + [(4.3, 6.8)] * (name == "paper")
    for x, y in sample:
        a = np.concatenate([HEADINGS_45, rng.uniform(-math.pi, math.pi, 3), [math.pi]])
        ox, oy, dx, dy = np.full(a.size, x), np.full(a.size, y), np.cos(a), np.sin(a)
        together = cast_rays(m.grid, cell, ox, oy, dx, dy)
        for k in (slice(0, 8), slice(8, 11), slice(11, 13)):
            few = cast_rays(m.grid, cell, ox[k], oy[k], dx[k], dy[k])
            for field, value in zip(few._fields, few):
                assert value.dtype == getattr(together, field).dtype, field
                np.testing.assert_array_equal(value, getattr(together, field)[k], err_msg=f"{field} at {x, y}")
    one = cast_rays(m.grid, cell, 4.3, 6.8, np.ones(1), np.zeros(1))          # scalar origins broadcast
    assert one.distance.shape == (1,) and one.distance[0] > 0


def _pillow_reduce(image, size):
    from PIL import Image
    return np.asarray(Image.fromarray(image).resize((size, size), Image.BILINEAR))


def test_pillows_bilinear_reduction_is_the_two_matrices_on_random_images():
    """Pillow's reduction, which the cameras use, against the filter written out (helpers.matrix_reduce):
    within one grey level everywhere; to the bit wherever Pillow takes the horizontal pass first
    (images no taller than wide: the cameras' are square)."""
    rng = np.random.default_rng(2)
    for trial in range(60):
        h, w = (int(v) for v in rng.integers(4, 130, 2))
        size = int(rng.integers(1, min(h, w) + 1))
        img = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        if trial % 2:
            img = np.cumsum(img, axis=1, dtype=np.uint8)          # smooth ramps, with wraps: edges
        ours, pillows = matrix_reduce(img, size).astype(int), _pillow_reduce(img, size).astype(int)
        assert ours.shape == pillows.shape and np.abs(ours - pillows).max() <= 1, (h, w, size)
        if h <= w:
            assert (ours == pillows).all(), (h, w, size)


def _check_rounded(got, exact):
    """got is exact rounded to the nearest grey level, wherever exact is not within 0.01 of a tie."""
    clear = np.abs(exact - np.floor(exact) - 0.5) > 0.01
    assert got.shape == exact.shape and (got[clear] == np.floor(exact[clear] + 0.5)).all()
    assert np.abs(got.astype(float) - exact).max() <= 0.51


def test_the_cameras_reduction_is_the_bilinear_filter_on_random_and_rendered_images():
    """StereoCameras.reduce against the filter written out one pixel at a time (helpers.triangle_reduce),
    to the nearest grey level, and against Pillow, within one (Pillow rounds after each pass)."""
    cams = StereoCameras(navmem.load_map("paper"))
    world = World("paper", seed=3)
    rng = np.random.default_rng(5)
    for trial in range(24):
        if trial < 8:
            img, size = cams.render(world.random_pose()).left, (10, 7, 13, 20, 1, 25, 3, 10)[trial]
        else:
            h, w = (int(v) for v in rng.integers(4, 60, 2))
            size, img = int(rng.integers(1, min(h, w) + 1)), rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        got = cams.reduce(img, size)
        assert got.dtype == np.uint8
        _check_rounded(got, triangle_reduce(img, size))
        assert np.abs(got.astype(int) - _pillow_reduce(img, size)).max() <= 1, (img.shape, size)


def test_the_cameras_reduce_to_every_size_from_10_to_100_within_a_grey_level_of_pillow():
    cams = StereoCameras(navmem.load_map("paper"))
    world = World("paper", seed=8)
    noise = np.random.default_rng(8).integers(0, 256, (100, 100, 3), dtype=np.uint8)
    for size in range(10, 101):
        for img in (cams.render(world.random_pose()).right, noise):
            got = cams.reduce(img, size)
            assert got.shape == (size, size, 3) and np.abs(got.astype(int) - _pillow_reduce(img, size)).max() <= 1
    assert (cams.reduce(noise, 100) == noise).all()                    # no reduction: the image itself
    for bad, words in ((101, r"size = 101 is out of range: it must be an integer in \[1, 100\]"),
                       (0, "size = 0 is out of range"), (2.5, "size = 2.5 is not an integer")):
        with pytest.raises(navmem.NavmemError, match="StereoCameras.reduce." + words):
            cams.reduce(noise, bad)


@pytest.mark.parametrize("width, height, reduced", [(100, 100, 10), (37, 20, 7), (20, 37, 5), (64, 64, 64)])
def test_the_cameras_reduce_a_batch_as_each_image(width, height, reduced):
    """StereoCameras.reduce of batches of every shape: the same as image by image, and within a grey
    level of Pillow's filter written out (helpers.matrix_reduce)."""
    cams = StereoCameras(navmem.load_map("paper"), CameraSettings(width=width, height=height, reduced=reduced))
    world = World("paper", seed=4)
    rng = np.random.default_rng(width)
    rendered = np.stack([np.stack(cams.render(world.random_pose())[:2]) for _ in range(3)])     # (3, 2, H, W, 3)
    noise = rng.integers(0, 256, (5, 2, height, width, 3), dtype=np.uint8)
    for images in (rendered, noise, noise[:2], np.concatenate([noise] * 60), noise[:0]):      # 600 images, none
        got = cams.reduce(images)
        assert got.shape == (*images.shape[:2], reduced, reduced, 3) and got.dtype == np.uint8
        for k, (pair, reduced_pair) in enumerate(zip(images, got)):
            for img, small in zip(pair, reduced_pair):
                assert (cams.reduce(img) == small).all()
                if k < 3:
                    assert np.abs(small.astype(int) - matrix_reduce(img, reduced)).max() <= 1
    assert (cams.reduce(noise[1, 1][None]) == cams.reduce(noise[1, 1])[None]).all()        # one image


def test_bilinear_weights_are_a_widened_triangle():
    w = bilinear_weights(100, 10) / 2 ** 22
    assert w.shape == (10, 100) and np.allclose(w.sum(axis=1), 1, atol=1e-5)
    # Output pixel 4 is centred on input 45: weights 1 - |x + 0.5 - 45| / 10 over 35..54, over their sum 10.
    x = np.arange(100)
    assert np.allclose(w[4], np.maximum(0, 1 - np.abs(x + 0.5 - 45) / 10) / 10, atol=1e-6)
    assert (bilinear_weights(8, 8) == np.eye(8) * 2 ** 22).all()      # no reduction: the identity



def test_the_alike_paper_map_renders_its_floor_and_ceiling_as_the_reference():
    """Its empty tiles have another palette, but no floor of theirs shows: on poses against walls, far
    down corridors, tilted and from above the walls."""
    world = World("paper", seed=9)
    for settings in (CameraSettings(), CameraSettings(tilt=math.radians(20)), CameraSettings(camera_height=0.7)):
        cams = StereoCameras(world.map, settings)
        poses = [world.random_pose() for _ in range(2)] + [(2.7, 4.0 + 0.151, -math.pi / 2), (2.7, 4.5, math.pi),
                                                           (4.5, 2.7, math.pi / 2)]
        for pose in poses:
            view, ref = cams.render(pose), reference_render(cams, pose)
            assert (view.left == ref[0]).all() and (view.right == ref[1]).all()



@pytest.mark.parametrize("name", ["paper-painted", "loop"])
def test_the_render_equals_the_per_ray_reference(name):
    world = World(name, seed=8)
    alike = StereoCameras(navmem.parse_map(navmem.bundled_maps()[name].read_text(encoding="utf-8")
                                           + "palettes:\n* stone\n"))            # one palette everywhere
    for cams in (world.cameras, alike):
        for _ in range(3):
            pose = world.random_pose()
            view, ref = cams.render(pose), reference_render(cams, pose)
            assert (view.left == ref[0]).all() and (view.right == ref[1]).all()
            assert (view.depth_left == ref[2]).all() and (view.depth_right == ref[3]).all()
    a, b = world.cameras.render(world.random_pose()), world.cameras.render(world.random_pose())
    assert (a.left != b.left).any()                    # each view its own arrays, not a reused buffer
