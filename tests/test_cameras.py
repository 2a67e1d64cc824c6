"""Stereo cameras: the vectorised raycaster against a plain per-ray reference, and the images."""
import hashlib
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import navmem
from navmem import CameraSettings, StereoCameras, World, cast_rays, reduce_image, split_rgb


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
    small = reduce_image(img)
    assert small.shape == (10, 10, 3) and small.dtype == np.uint8
    assert (small[:, :4] == (200, 0, 0)).all() and (small[:, 6:] == (0, 0, 200)).all()
    assert (reduce_image(np.full((100, 100, 3), 77, np.uint8)) == 77).all()
    with pytest.raises(navmem.NavmemError, match=r"expects an \(H, W, 3\) uint8 RGB image, not float64"):
        reduce_image(img / 255.0)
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
