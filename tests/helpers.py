"""Helpers that tests in more than one file need; their shared fixtures are in conftest.py.

Every test file, in tests/ and in tests/lab/ alike, imports them as ``from helpers import ...``:
setup.cfg puts tests/ on pytest's ``pythonpath``.
"""
import contextlib
import io
import os
import signal
import time
from pathlib import Path

import numpy as np
from PIL import Image

import navmem
import navmem_lab

ROOT = Path(navmem.__file__).resolve().parent
ENV = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")      # the worktree's navmem, not an installed one


# Small models, trained in seconds: the shared fixtures' (conftest.py), and tests that train their own.
TINY_PIM = dict(data=navmem_lab.PIMDataSettings(per_region=4, test_per_region=2),
                region=navmem.RegionSettings(layer1_per_class=1, layer2_per_class=1, placement_epochs=1),
                view=navmem.ViewSettings(n_classes=4))
SMALL_PIM = dict(data=navmem_lab.PIMDataSettings(per_region=12, test_per_region=4),
                 region=navmem.RegionSettings(layer1_per_class=2, layer2_per_class=2, placement_epochs=3),
                 view=navmem.ViewSettings(n_classes=5))


# -- child processes, killed on cue -----------------------------------------------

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


# -- the command line in this process ---------------------------------------------

def cli(*args):
    """Run navmem's main in this process: (exit status, stdout, stderr)."""
    import navmem_lab as lab  # only the lab's tests call it
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = lab.main([str(a) for a in args])
        except SystemExit as exit:
            code = exit.code
    return code, out.getvalue(), err.getvalue()


# -- pictures ---------------------------------------------------------------------

def png_size(data: bytes) -> tuple:
    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "PNG"
        return im.size


# -- a package of behaviour plugins: one good, five broken, one entry point to nothing ---

GOOD_PLUGIN = '"""Wiggle along a corridor, never backing."""\nNAME = "wiggle"\nREGION_KINDS = ("corridor",)\n' \
       'INPUTS = ("class_of_view", "class_of_contact")\nEXIT = "straight"\nENDS = "region_left"\n' \
       'ACTIONS = ("forward", "spin_left", "spin_right")\n'
BROKEN_PLUGINS = {
    "explodes": "raise RuntimeError('boom')\n",
    "typo": "NAME = 'typo'\nREGION_KINDS = (\n",
    "quits": "import sys\nsys.exit(3)\n",
    "flies": GOOD_PLUGIN.replace('"wiggle"', '"flies"').replace('"spin_right"', '"fly"'),
    "smells": GOOD_PLUGIN.replace('"wiggle"', '"smells"').replace('"class_of_view"', '"class_of_smell"'),
}
PLUGIN_PROBLEMS = {"explodes": "cannot be imported: RuntimeError: boom", "typo": "cannot be imported: SyntaxError",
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
    for name, text in {"wiggle": GOOD_PLUGIN, **BROKEN_PLUGINS}.items():
        (pkg / f"{name}.py").write_text(text)
    info = root / "studentplugins-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: studentplugins\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[navmem.behaviours]\n" + "".join(
        f"{name} = studentplugins.{name}\n" for name in ["wiggle", "ghost", *BROKEN_PLUGINS]))


# -- slow, obvious references of the world and the cameras ------------------------

def clearance(m, x, y):
    """Distance from (x, y) to the nearest wall cell, over the whole grid (slow and obvious)."""
    c = m.settings.cell_size
    iy, ix = np.nonzero(m.grid)
    dx = np.maximum(np.maximum(ix * c - x, 0), x - (ix + 1) * c)
    dy = np.maximum(np.maximum(iy * c - y, 0), y - (iy + 1) * c)
    return float(np.sqrt(dx * dx + dy * dy).min())


def reference_render(cams, pose):
    """Both cameras, one ray and one pixel at a time (plain loops over the render's formulas, in the
    same float32 steps): the texture row of the wall hit, or the floor or ceiling of the tile seen."""
    s, m = cams.settings, cams.map
    th, tw = navmem.TEXTURE_SIZE
    ts, f32 = m.settings.tile_size, np.float32
    ox, oy, dx, dy = cams.rays(pose)
    hits = navmem.cast_rays(m.grid, m.settings.cell_size, ox, oy, dx, dy)
    textures = {}
    n = m.settings.cells_per_tile
    tiles = m.palette_index[n // 2::n, n // 2::n].ravel()
    sky_start = len(m.palettes) * 2 * th * tw
    out = np.zeros((2 * s.width, s.height, 3), np.uint8)
    for col in range(2 * s.width):
        z, side = hits.distance[col], int(hits.side[col])
        pal = int(m.palette_index[hits.iy[col], hits.ix[col]])
        if (pal, side) not in textures:
            textures[pal, side] = navmem.wall_texture(m.palettes[pal], side)
        u = int((hits.u[col] % ts) * (tw / ts)) % tw
        for row in range(s.height):
            slope, far = cams._slope[row, 0], cams._sky_dist[row, 0]
            v = int((f32(slope * f32(z)) + f32(s.camera_height)) * cams._texel_per_m + f32(th)) - th
            if 0 <= v < th:
                out[col, row] = textures[pal, side][v, u]
            else:
                tx = int(far * f32(dx[col] / ts) + f32(ox[col] / ts))
                ty = int(far * f32(dy[col] / ts) + f32(oy[col] / ts))
                tile = min(max(ty * m.cols + tx, 0), len(tiles) - 1)
                out[col, row] = np.frombuffer(cams.colour_table[sky_start + tiles[tile] * s.height + row].tobytes(), np.uint8)
    out = out.transpose(1, 0, 2)
    return out[:, :s.width], out[:, s.width:], hits.distance[:s.width], hits.distance[s.width:]


def bilinear_weights(n_in: int, n_out: int) -> np.ndarray:
    """The (n_out, n_in) matrix W of Pillow's bilinear reduction along one axis, out = W · in, in its
    fixed-point form (units of 2^-22): a triangle filter widened by the reduction factor s = n_in / n_out,
    so that output pixel o, centred at c = (o + 0.5)·s, weighs input x by max(0, 1 - |x + 0.5 - c| / s)
    over x in [round(c - s), round(c + s)), the weights normalised to sum 1 (the paper's "integrated
    scaling")."""
    scale = n_in / n_out
    width = max(scale, 1.0)
    w = np.zeros((n_out, n_in))
    for o in range(n_out):
        centre = (o + 0.5) * scale
        lo, hi = max(int(centre - width + 0.5), 0), min(int(centre + width + 0.5), n_in)
        taps = [max(0.0, 1.0 - abs((x - centre + 0.5) * (1.0 / width))) for x in range(lo, hi)]
        total = 0.0
        for tap in taps:                                 # summed in order, as Pillow does
            total += tap
        w[o, lo:hi] = np.floor(np.array(taps) / (total or 1.0) * (1 << 22) + 0.5)
    return w


def matrix_reduce(image: np.ndarray, size: int = 10) -> np.ndarray:
    """An (H, W, 3) uint8 image reduced to (size, size, 3) as two matrix products, Wy · image · Wxᵀ per
    colour plane, each pass rounded to grey levels as Pillow rounds it (floor(t / 2^22 + 1/2), clipped),
    the horizontal pass first: Pillow's own order on images no taller than wide."""
    def grey(t):
        return np.clip(np.floor((t + (1 << 21)) / (1 << 22)), 0, 255)
    h, w, _ = image.shape
    planes = image.astype(np.float64).transpose(2, 0, 1)                           # (colour, y, x)
    rows = grey(planes @ bilinear_weights(w, size).T)                               # (colour, y, o)
    return grey(bilinear_weights(h, size) @ rows).transpose(1, 2, 0).astype(np.uint8)



def triangle_reduce(image: np.ndarray, size: int) -> np.ndarray:
    """The bilinear reduction of an (H, W, 3) image to (size, size, 3), unrounded, in float64, one output
    pixel at a time: along an axis of n inputs, output o (centred at c = (o + 0.5)·n/size) weighs input
    x by max(0, 1 - |x + 0.5 - c| / (n/size)), the weights over the axis scaled to sum 1."""
    def taps(n, o):
        s = n / size
        t = np.array([max(0.0, 1.0 - abs(x + 0.5 - (o + 0.5) * s) / s) for x in range(n)])
        return t / t.sum()
    h, w, _ = image.shape
    out = np.zeros((size, size, 3))
    for i in range(size):
        for j in range(size):
            out[i, j] = np.einsum("y,x,yxc->c", taps(h, i), taps(w, j), image.astype(np.float64))
    return out

# -- codebooks for the LVQ rules ---------------------------------------------------

def two_codebooks():
    """Two codebooks of 6 prototypes (2 a class) over 40 samples of 3 classes in 3-D, trained by
    train_codebooks(rule) for 2 epochs from 0.1 with seed 9; and the sample order those epochs visit
    (the same seed's permutations), for a test to replay one sample at a time.
    Returns (Z, y, m0, labels, steps, train): train(rule) gives the batched result."""
    rng = np.random.default_rng(4)
    y = rng.integers(0, 3, 40)
    Z = rng.normal(size=(2, 40, 3)) + y[None, :, None]
    m0, labels = rng.normal(size=(2, 6, 3)), np.tile([0, 0, 1, 1, 2, 2], (2, 1))
    order = np.random.default_rng(9)
    steps = np.concatenate([order.permutation(40) for _ in range(2)])
    train = lambda rule: navmem.train_codebooks(Z, y, m0.copy(), labels, rule, 2, 0.1, np.random.default_rng(9))
    return Z, y, m0, labels, steps, train


def overlapping_classes():
    """720 samples of 18 classes in 20-D that overlap so much that a nearest-prototype rule is right
    on about a quarter of them, as on one colour plane of a 10x10 view."""
    rng = np.random.default_rng(0)
    y = np.repeat(np.arange(18), 40)
    return rng.normal(0, 0.35, (18, 20))[y] + rng.normal(size=(len(y), 20)), y


# -- a map turned by quarter turns (the paper's "except for a rotation") ------------

CLOCKWISE = {"N": "E", "E": "S", "S": "W", "W": "N"}


def turned_side(side: str, quarters: int) -> str:
    """``side`` of a tile after the map is turned ``quarters`` quarter turns clockwise."""
    for _ in range(quarters % 4):
        side = CLOCKWISE[side]
    return side


def rotate_map(m, quarters: int):
    """The map ``m`` turned ``quarters`` quarter turns clockwise, written out as text and parsed again:
    every tile, its label and its palette move with it (tile (row, col) of an n-row map goes to
    (col, n - 1 - row) for each quarter turn)."""
    by_openings = {"".join(sorted(opens)): tile for tile, (_, opens) in navmem.TILES.items()}
    cells = {(r.row, r.col): r for r in m.regions}
    rows, cols = 1 + max(r for r, _ in cells), 1 + max(c for _, c in cells)
    placed = {}
    for (row, col), reg in cells.items():
        r, c, n = row, col, rows
        for _ in range(quarters % 4):
            r, c, n = c, n - 1 - r, (cols if n == rows else rows)
        placed[(r, c)] = reg
    height, width = (rows, cols) if quarters % 2 == 0 else (cols, rows)
    layout, labels = [], []
    for r in range(height):
        tiles, names = "", []
        for c in range(width):
            reg = placed.get((r, c))
            if reg is None:
                tiles, names = tiles + ".", names + ["."]
                continue
            opens = "".join(sorted(turned_side(side, quarters) for side in reg.openings))
            tiles, names = tiles + by_openings[opens], names + [reg.label]
        layout.append(tiles)
        labels.append(" ".join(names))
    palettes = sorted({r.palette for r in m.regions})
    if len(palettes) != 1:
        raise ValueError("rotate_map turns maps of one palette")
    text = "layout:\n" + "\n".join(layout) + "\n\nlabels:\n" + "\n".join(labels) + f"\n\npalettes:\n* {palettes[0]}\n"
    return navmem.parse_map(text, name=f"{m.name}-turned-{quarters % 4}")


# -- the belief's dense transition: the tests' reference ----------------------------

def dense_transition(m, exit):
    """T[j, i] = P(x' = j | x = i, the robot left by ``exit``), (P, P), built from the map's neighbours
    as the formula writes it: ``exit`` relative to the side place i was entered by (left, straight,
    right, back) or a side N, E, S, W (with a compass); 1 where place j is across that side of i's
    region (entered by the opposite side), a zero column where it is a wall; None is the identity.
    navmem's belief does without it (navmem.place_moves: one number a place)."""
    where = navmem.places(m)
    if exit is None:
        return np.eye(len(where))
    T = np.zeros((len(where), len(where)))
    for i, (label, entry) in enumerate(where):
        side = navmem.exit_side(entry, exit)
        across = m.neighbours(label).get(side)
        if across is not None:
            T[where.index((across.label, navmem.OPPOSITE_SIDE[side])), i] = 1.0
    return T
