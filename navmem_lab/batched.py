"""navmem_lab.batched: many robots stepped at once, and many poses rendered at once, for the vector env.

Robots is B robots on one map, World's physics and contact sensors on arrays: robot k does, to the
bit, what navmem.World does with the same pose and action (tests/lab/test_batched.py and the World
tests parametrised over both check it). render_many renders many poses with one call of the ray
caster. NavMemVectorEnv (envs) steps its robots with them; `navmem bench` measures them
against a World a robot (docs/guide/many-robots.rst).

Uses from navmem.py: World (its moves, random poses and halvings), Pose, RobotSettings, ACTION_NAMES,
integrate_pose, wrap_angle, NO_CONTACT and CONTACT_BORDERS (2. World and robot); CameraSettings,
StereoCameras and StereoView (3. Stereo cameras); NavmemError and check_range (0).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from navmem import (
    ACTION_NAMES,
    CONTACT_BORDERS,
    NO_CONTACT,
    CameraSettings,
    NavmemError,
    Pose,
    RobotSettings,
    StereoCameras,
    StereoView,
    World,
    check_range,
    integrate_pose,
    wrap_angle,
)


def contact_classes(contacts) -> np.ndarray:
    """class_of_contact for every row of (n, 4) contacts (front, back, left, right)."""
    contacts = np.asarray(contacts, bool)
    one = np.where(contacts[:, 0], 6, np.where(contacts[:, 2], 7, np.where(contacts[:, 3], 8, 9)))
    n = contacts.sum(axis=1)
    return np.where(n == 0, NO_CONTACT, np.where(n > 1, 10, one))


class RobotSteps(NamedTuple):
    """What one step of Robots did: Step's fields, one row per robot."""

    poses: np.ndarray
    """(n, 3) x, y [m], theta [rad] after the step."""
    rotation: np.ndarray
    """(n,) heading change [rad]."""
    distance: np.ndarray
    """(n,) straight-line distance moved [m]."""
    blocked: np.ndarray
    """(n,) True where a wall stopped the move short."""
    contacts: np.ndarray
    """(n, 4) contact sensors: front, back, left, right."""
    class_of_contact: np.ndarray
    """(n,) 5..10, as World's."""




OPEN_REACH = 4
"""Cells: open_radii looks no farther for walls (its radii are capped at OPEN_REACH cells)."""


def open_radii(grid: np.ndarray, cell: float, reach: int = OPEN_REACH) -> np.ndarray:
    """Per cell, the least gap [m] between the cell's square and a wall cell's square, less 1e-9 (0 on walls),
    over the walls within ``reach`` cells along each axis; a cell with none that near gets
    reach * cell, which every farther wall's gap is at least. Memory in the grid's size."""
    grid = np.asarray(grid, bool)
    h, w = grid.shape
    walls = np.pad(grid, reach)                    # outside the grid: no wall, as before
    best = np.full(grid.shape, float(reach))
    for dy in range(-reach, reach + 1):
        for dx in range(-reach, reach + 1):
            gap = math.hypot(max(abs(dx) - 1, 0), max(abs(dy) - 1, 0))   # between two squares [cells]
            near = walls[reach + dy:reach + dy + h, reach + dx:reach + dx + w]
            np.minimum(best, np.where(near, gap, np.inf), out=best)
    out = best * cell - 1e-9
    out[grid] = 0.0
    return out


_FINE = {}              # (grid, cell, radii, sub) -> the fine clearance classes of a map, made once


def fine_clearance(grid: np.ndarray, cell: float, radius: float, reach: float, sub: int) -> np.ndarray:
    """Per little square of side cell/sub, (rows·sub, cols·sub) uint8: 0 where a disk of radius
    ``reach`` centred anywhere in it touches no wall, 1 where one of ``radius`` touches none, 2
    elsewhere (there the exact test decides). From the least gap between the square, grown by
    1e-7 m on every side (a point's rounding to its square), and the wall cells within reach,
    less 1e-9 m, as open_radii: a lower bound of the distance to every wall."""
    grid = np.asarray(grid, bool)
    key = (grid.tobytes(), grid.shape, cell, radius, reach, sub)
    if key not in _FINE:
        h, w = grid.shape
        coarse = open_radii(grid, cell)
        out = np.empty((h, sub, w, sub), np.uint8)
        out[...] = np.where(coarse >= reach, 0, 2)[:, None, :, None]
        iy, ix = np.nonzero(~grid & (coarse < reach))         # the free cells near a wall
        near = math.ceil(reach / cell)                         # walls farther are more than reach away
        walls = np.pad(grid, near, constant_values=True)
        f, grow, j = cell / sub, 1e-7, np.arange(sub)
        edges = [(i[:, None] * cell + j * f - grow, i[:, None] * cell + (j + 1) * f + grow) for i in (ix, iy)]
        best = np.full((len(iy), sub, sub), np.inf)          # [cell, little row, little column]
        for dy in range(-near, near + 1):
            for dx in range(-near, near + 1):
                wall = walls[iy + near + dy, ix + near + dx]
                gaps = []
                for (lo, hi), i, d in zip(edges, (ix, iy), (dx, dy)):
                    w0 = ((i + d) * cell)[:, None]
                    gaps.append(np.maximum(np.maximum(w0 - hi, lo - (w0 + cell)), 0.0))
                gap = np.hypot(gaps[1][:, :, None], gaps[0][:, None, :])
                np.minimum(best, np.where(wall[:, None, None], gap, np.inf), out=best)
        best -= 1e-9
        out[iy, :, ix, :] = np.where(best >= reach, 0, np.where(best >= radius, 1, 2))
        if len(_FINE) >= 8:
            _FINE.clear()
        _FINE[key] = out.reshape(h * sub, w * sub)
    return _FINE[key]


def halving_paths(levels: int = 10) -> tuple:
    """For every place World's halvings can end, lo = k / 2^levels: the points they asked on the way,
    (2^levels, levels) fractions of the arc, and the answers (True: clear) that lead there."""
    k, j = np.arange(2 ** levels)[:, None], np.arange(1, levels + 1)
    low = k & ~((1 << (levels + 1 - j)) - 1)                   # what halving j starts from
    return (low + (1 << (levels - j))) / 2 ** levels, ((k >> (levels - j)) & 1).astype(bool)


class Robots:
    """B robots on one map, stepped at once: World's physics and contact sensors, vectorised.

    >>> robots = Robots(load_map("paper"), 64, seed=0)
    >>> steps = robots.step(np.zeros(64, int))       # every robot forward; steps.poses is (64, 3)

    Robot k does exactly what ``World`` does with the same pose and action, to the
    bit (the same floating-point operations, on arrays): the same arc, the same
    bisection to the wall, the same slide along it, the same contact sensors. The
    robots do not see or touch each other. ``see(k)`` renders robot k's cameras.

    Most robots, most steps, end their move far from every wall: a table of the map in
    squares of 1.25 cm (fine_clearance) says so, and they need nothing more. Only those
    near a wall take the exact tests (World's, on arrays), and a blocked move's ten halvings
    are guessed and checked at once (_stop_at_wall).

    Parameters
    ----------
    map : Map or str
    n : int
        How many robots.
    robot : RobotSettings, optional
    camera : CameraSettings, optional
        As World's: the robots' body and physics, and the cameras ``see`` renders with.
    seed : int, optional
        Seeds the random start poses.
    poses : (n, 3) array, optional
        The start poses (x [m], y [m], theta [rad]); by default random free poses.
    """

    _PATHS = halving_paths()

    def __init__(self, map, n: int, robot: RobotSettings | None = None, camera: CameraSettings | None = None,
                 seed=None, poses=None):
        check_range("Robots", "n", n, 1, None, integer=True)
        self.world = World(map, robot, camera, seed=seed)        # the checks, the cameras, random poses
        self.map, self.robot, self.n = self.world.map, self.world.robot, n
        c, r = self.map.settings.cell_size, self.robot.radius
        self._c, self._reach = c, r + self.robot.contact_margin
        # The grid with a margin of wall around it, flat, so that the cells near a robot are one lookup.
        self._pad = math.floor(2 * self._reach / c) + 3
        grid = np.pad(self.map.grid.astype(bool), self._pad, constant_values=True)
        self._flat, self._stride = grid.ravel(), grid.shape[1]
        self._span = {}                 # radius -> (cells per axis k, 0..k-1, flat offsets of the k x k cells)
        for radius in (r, self._reach):
            k = math.floor(2 * radius / c) + 2          # <= _pad: radius <= reach, so the k x k cells stay on the pad
            dy, dx = np.divmod(np.arange(k * k), k)
            self._span[radius] = (np.arange(k, dtype=float), (dy * self._stride + dx).reshape(k, k))
        self._corner = self._pad * self._stride + self._pad         # flat index of cell (0, 0)
        dy, dx = np.divmod(np.arange(16), 4)
        self._ar4, self._off4 = np.arange(4.0), (dy * self._stride + dx).reshape(4, 4)
        h, w = self.map.grid.shape
        sub = 16 if h * w * 256 <= 2 ** 24 else 4 if h * w * 16 <= 2 ** 24 else 1
        self._fine = fine_clearance(self.map.grid, c, r, self._reach, sub).ravel()   # squares of cell/sub
        self._per_m, self._fine_stride = sub / c, w * sub
        moves = np.array(self.world.moves)                   # (actions, 2): v [m/s], omega [rad/s]
        dt = self.robot.dt
        straight = np.abs(moves[:, 1]) < 1e-12
        self._omega, self._straight = moves[:, 1], straight
        # Per action, so that one formula serves both kinds of move: x + (vs·dt·cos θ + ρ·(sin θ' - sin θ)),
        # with vs = v and ρ = 0 for a straight move, vs = 0 and ρ = v/ω on an arc (the terms that drop are 0).
        self._vs = np.where(straight, moves[:, 0], 0.0)
        self._rho = np.where(straight, 0.0, moves[:, 0] / np.where(straight, 1.0, moves[:, 1]))
        self._wdt = moves[:, 1] * dt
        self._borders = np.array([a for a, _ in CONTACT_BORDERS])
        self._border_quarters = np.zeros((4, 4), bool)             # border j fires quarters qa and qb
        for j, (_, (qa, qb)) in enumerate(CONTACT_BORDERS):
            self._border_quarters[j, [qa, qb]] = True
        self.poses = np.empty((n, 3))
        self.reset(poses)

    def reset(self, poses=None, which=None) -> np.ndarray:
        """Put robots ``which`` (default all) at ``poses`` (k, 3), or at random free poses; returns all poses."""
        which = np.arange(self.n) if which is None else np.atleast_1d(which)
        if poses is None:
            poses = [self.world.random_pose() for _ in which]
        poses = np.asarray(poses, float).reshape(-1, 3)
        if len(poses) != len(which):
            raise NavmemError(f"Robots.reset: {len(poses)} poses for {len(which)} robots")
        self.poses = self.poses.copy()
        for k, pose in zip(which, poses):
            self.poses[k] = self.world.reset(pose)                 # checked free, heading wrapped
        return self.poses

    def clearance_classes(self, x, y) -> np.ndarray:
        """The fine clearance class (0 clear of reach, 1 clear, 2 unknown) of every point."""
        return self._fine[(y * self._per_m).astype(np.intp) * self._fine_stride + (x * self._per_m).astype(np.intp)]

    def _cells(self, z, r: float) -> tuple:
        """The k x k cells World's loops visit around each point of z (2, m) = (x, y) for a radius r:
        their edges lo, hi (2, m, k) [m] along x and along y, where each axis's cells pass World's
        range (2, m, k), and (m, k, k) whether each is a wall."""
        c, (ar, offsets) = self._c, self._span[r]
        first = np.floor((z - r) / c)                              # World's range: first .. last cell
        last = np.floor((z + r) / c)
        cells = first[:, :, None] + ar                             # cell indices, as floats (exact)
        lo, hi = cells * c, (cells + 1) * c
        corner = (first[1] * self._stride + first[0]).astype(np.intp) + self._corner
        return lo, hi, cells > last[:, :, None], self._flat[corner[:, None, None] + offsets]

    def _clear(self, z, r: float) -> np.ndarray:
        """World.is_clear for every point of z (2, m) = (x, y): True where a disk of radius r touches no wall.

        (World's also says False where the disk's square leaves the map; the map's outer ring of
        wall, a cell wide, keeps every disk that is near free space from reaching that far.)"""
        lo, hi, outside, wall = self._cells(z, r)
        zc = z[:, :, None]
        d = np.maximum(np.maximum(lo - zc, zc - hi), 0.0)        # y0 - y, y - y1 or 0, as World's
        d[outside] = np.inf
        d *= d
        wall &= (d[0][:, None, :] + d[1][:, :, None]) < r * r
        return ~wall.reshape(len(wall), -1).any(axis=1)

    def _gaps(self, points, x, y) -> np.ndarray:
        """Distance [m] from points (2, m, P) to the nearest wall cell of the 4 x 4 around each start
        (x, y) (m,): the walls a step from there can meet."""
        c = self._c
        first = np.floor((np.stack([x, y]) - (self.robot.radius + 0.05)) / c)
        lo = (first[:, :, None] + self._ar4) * c                   # (2, m, 4)
        corner = (first[1] * self._stride + first[0]).astype(np.intp) + self._corner
        wall = self._flat[corner[:, None, None] + self._off4]    # (m, 4, 4)
        q = points[:, :, :, None]
        d = np.maximum(np.maximum(lo[:, :, None, :] - q, q - (lo[:, :, None, :] + c)), 0.0)
        d *= d
        d2 = np.where(wall[:, None], d[0][:, :, None, :] + d[1][:, :, :, None], np.inf)
        return np.sqrt(d2.reshape(*d2.shape[:2], -1).min(axis=2))

    @staticmethod
    def _arc(x, y, th, vs, rho, omega, t):
        """integrate_pose's (x, y) after t [s] on arrays, in the form x + (vs·t·cos θ + ρ·(sin θ' - sin θ)),
        which gives its very numbers (see __init__)."""
        a, th2 = vs * t, th + omega * t
        s, c = np.sin(th), np.cos(th)
        return x + (a * c + rho * (np.sin(th2) - s)), y + (a * s - rho * (np.cos(th2) - c))

    def step(self, actions) -> RobotSteps:
        """Drive every robot one time step with its action (indices into ACTION_NAMES, shape (n,))."""
        actions = np.asarray(actions)
        if actions.shape != (self.n,) or not np.issubdtype(actions.dtype, np.integer) \
                or actions.min() < 0 or actions.max() >= len(ACTION_NAMES):
            raise NavmemError(f"Robots.step takes ({self.n},) action indices 0..{len(ACTION_NAMES) - 1}, "
                              f"not {actions.dtype} of shape {actions.shape}")
        x, y, th = self.poses.T
        wdt = self._wdt[actions]
        ex, ey = self._arc(x, y, th, self._vs[actions], self._rho[actions], self._omega[actions], self.robot.dt)
        poses = np.stack([ex, ey, np.where(self._straight[actions], th, wrap_angle(th + wdt))], axis=1)
        near = self.clearance_classes(ex, ey)
        blocked = np.zeros(self.n, bool)
        contacts = np.zeros((self.n, 4), bool)
        classes = np.full(self.n, NO_CONTACT)
        slow = np.flatnonzero(near)
        if len(slow):
            maybe = slow[near[slow] == 2]
            if len(maybe):
                hit = maybe[~self._clear(poses[maybe, :2].T, self.robot.radius)]
                if len(hit):
                    blocked[hit] = True
                    self._stop_at_wall(hit, x[hit], y[hit], th[hit], actions[hit], poses)
            contacts[slow] = self._contacts_at(poses[slow].T)
            classes[slow] = contact_classes(contacts[slow])
        self.poses = poses
        return RobotSteps(poses, wdt, np.hypot(poses[:, 0] - x, poses[:, 1] - y), blocked, contacts, classes)

    def _stop_at_wall(self, b, x, y, th, actions, poses) -> None:
        """World.step's blocked move for robots b: the ten halvings of the clear part of the arc, the
        slide along the wall; written into poses.

        The halvings are not asked one after the other. Where they end, lo = k / 1024, is guessed
        first (where a parabola through the gaps to the walls at the start, half-way and at the
        end crosses 0), and the ten points World's halvings would ask on their way to k - 1, k and
        k + 1 are tested in one call: where each answer is the one that leads to a guess, they end
        there (the same points asked, the same answers; one guess at most can pass). Under random
        actions 997 blocked moves in 1000 pass (7 in 10 are pressed against a wall: k = 0); for the others
        World's own halvings run (World.clear_part)."""
        dt, r, m = self.robot.dt, self.robot.radius, len(b)
        vs, rho, omega = self._vs[actions, None], self._rho[actions, None], self._omega[actions, None]
        xc, yc, tc = x[:, None], y[:, None], th[:, None]
        ex, ey = poses[b, 0], poses[b, 1]
        hx, hy = self._arc(x, y, th, vs[:, 0], rho[:, 0], omega[:, 0], dt * 0.5)
        g0, gm, g1 = (self._gaps(np.array([[x, hx, ex], [y, hy, ey]]).transpose(0, 2, 1), x, y) - r).T
        with np.errstate(all="ignore"):
            # The first root in [0, 1] of the parabola through the three (a curve bends its distance),
            # else of the two lines between them.
            a = 2 * (g1 - 2 * gm + g0)
            b_ = g1 - g0 - a
            q = -(b_ + np.copysign(np.sqrt(np.maximum(b_ * b_ - 4 * a * g0, 0.0)), b_)) / 2
            roots = np.stack([q / a, g0 / q])
            roots[~((roots >= 0) & (roots <= 1)) | (b_ * b_ < 4 * a * g0)] = np.inf
            t = np.where(gm < 0, 0.5 * g0 / (g0 - gm), 0.5 + 0.5 * gm / (gm - g1))
            t = np.where(np.isfinite(roots.min(axis=0)), roots.min(axis=0), t)
        guess = np.clip(np.nan_to_num(np.floor(t * 1024)), 1, 1022).astype(np.intp)[:, None] + (-1, 0, 1)
        mids, answers = self._PATHS
        frac = np.concatenate([mids[guess].reshape(m, 30), guess / 1024], axis=1)   # 3 x 10 asked, 3 ends
        px, py = self._arc(xc, yc, tc, vs, rho, omega, dt * frac)
        ok = self._clear(np.stack([px[:, :30].ravel(), py[:, :30].ravel()]), r).reshape(m, 3, 10)
        right = (ok == answers[guess]).all(axis=2)                          # (m, 3): at most one is
        which = right.argmax(axis=1)
        px, py = px[np.arange(m), 30 + which], py[np.arange(m), 30 + which]
        for j in np.flatnonzero(~right.any(axis=1)):                      # wrong guesses: World's own halvings
            v, om = self.world.moves[actions[j]]
            start = Pose(float(x[j]), float(y[j]), float(th[j]))
            px[j], py[j], _ = integrate_pose(start, v, om, dt * self.world.clear_part(start, v, om))
        # Slide, what is left of the move along each axis on its own: (ex, py), then (x', ey) with
        # x' = ex if that was clear, else px; (ex, ey) itself is blocked, so only (px, ey) is asked.
        ok = self._clear(np.stack([np.concatenate([ex, px]), np.concatenate([py, ey])]), r)
        slide_x = ok[:m]
        poses[b, 0] = np.where(slide_x, ex, px)
        poses[b, 1] = np.where(~slide_x & ok[m:], ey, py)
        poses[b, 2] = wrap_angle(th + self._wdt[actions])

    def _contacts_at(self, z) -> np.ndarray:
        """World.contacts at every pose of z (3, m) = (x, y, theta), (m, 4) bool: front, back, left, right."""
        reach, m = self._reach, z.shape[1]
        lo, hi, outside, wall = self._cells(z[:2], reach)
        zc = z[:2, :, None]
        rel = np.minimum(np.maximum(zc, lo), hi) - zc               # nearest point of each cell, from the centre
        sq = rel * rel
        sq[outside] = np.inf
        wall &= (sq[0][:, None, :] + sq[1][:, :, None]) < reach * reach     # the wall cells within reach
        th = z[2]
        b = wrap_angle(np.arctan2(rel[1][:, :, None], rel[0][:, None, :]) - th[:, None, None])
        ab = np.abs(b)
        quarter = np.where(ab <= math.pi / 4, 0, np.where(ab >= 3 * math.pi / 4, 1, np.where(b > 0, 2, 3)))
        fired = ((quarter[:, :, :, None] == np.arange(4)) & wall[:, :, :, None]).reshape(m, -1, 4).any(axis=1)
        # The four borders' segments, reach long, against the cells within reach, both axes at once:
        # _segment_hits_box's slabs on (axis, robot, border, cell along that axis).
        ang = th[:, None] + self._borders
        d = reach * np.stack([np.cos(ang), np.sin(ang)])[:, :, :, None]
        p, a0, a1 = z[:2, :, None, None], lo[:, :, None, :], hi[:, :, None, :]
        flat = np.abs(d) < 1e-15
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (a0 - p) / d, (a1 - p) / d
        out = flat & ((p < a0) | (p > a1))
        low, high = np.where(flat, 0.0, np.minimum(t0, t1)), np.where(flat, 1.0, np.maximum(t0, t1))
        low = np.maximum(np.maximum(low[0][:, :, None, :], low[1][:, :, :, None]), 0.0)
        high = np.minimum(np.minimum(high[0][:, :, None, :], high[1][:, :, :, None]), 1.0)
        hit = wall[:, None] & ~(out[0][:, :, None, :] | out[1][:, :, :, None] | (low > high))
        hit = hit.reshape(m, 4, -1).any(axis=2)                                       # (robot, border)
        return fired | (hit[:, :, None] & self._border_quarters).any(axis=1)

    def contacts(self) -> np.ndarray:
        """World.contacts for every robot, (n, 4) bool: front, back, left, right."""
        fired = np.zeros((self.n, 4), bool)
        near = np.flatnonzero(self.clearance_classes(self.poses[:, 0], self.poses[:, 1]))
        if len(near):
            fired[near] = self._contacts_at(self.poses[near].T)
        return fired

    def see(self, k: int) -> StereoView:
        """Robot k's two camera images and depths."""
        return self.world.cameras.render(self.poses[k])

    def __repr__(self):
        return f"Robots({self.n} on {self.map.name!r})"


def render_many(cameras: StereoCameras, poses) -> list:
    """cameras.render() of every pose, as a list of StereoView: the rays of all of them cast in one
    call (StereoCameras.columns: the per-column work, where the calls cost more than the arithmetic),
    then every image composed on its own (StereoCameras.compose: its pixels stay in the cache). The
    same images as render's, to the bit."""
    rays = [cameras.rays(p) for p in poses]
    if not rays:
        return []
    z, base = cameras.columns(*(np.concatenate(part) for part in zip(*rays)))
    n = 2 * cameras.settings.width
    return [cameras.compose(z[k * n:(k + 1) * n], base[k * n:(k + 1) * n], *ray) for k, ray in enumerate(rays)]
