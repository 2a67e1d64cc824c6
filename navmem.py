"""navmem: navigation with memory in a partially observable environment.

A small, teachable re-implementation of the robot-navigation system of
A. Montesanto, G. Tascini, P. Puliti and P. Baldassarri, "Navigation with
Memory in a Partially Observable Environment". A differential-drive robot moves
through an indoor maze of corridors, curves, three-way and four-way crossings;
it sees through two cameras (stereo, 100x100 RGB reduced to 10x10) and feels
walls through four contact sensors.

This file is the paper's system and nothing else. It reads top to bottom in
the order of the data flow (Figure 1 of the paper):

    0. Errors and checks .... NavmemError, the range checks, the variants seam
    1. Map .................. text maps of region tiles -> occupancy grid
    2. World and robot ...... pose, differential drive, contact sensors
    3. Stereo cameras ....... vectorised raycaster, 10x10 reduction, RGB planes
    4. Processing Image Module  LVQ rules, Region Classifier (LVQ2), stereo
                              distance profile, View Classifier (Kohonen VQ)
    5. Learning core ........ Q update, exploration, Dyna planning, SMDP update
    6. Memory ............... the turned angle; the belief over places
    7. Behaviours ........... the plugin contract, check_behaviour, the registry
    8. Coordinator .......... activations (state, reward, ending), a behaviour
                              learning alone, the upper level

What is built on top of it (the training views, experiments, sweeps, plots and
pictures, model files, variants, the demo, bench, the Gymnasium environment, the
`navmem` command line) is the lab, a package beside this file; navmem.py never
names it.

Conventions: metres [m], seconds [s] and radians [rad] (degrees only on the
command line and in plots); x to the east, y to the north, headings
counter-clockwise from the east. Every random choice comes from a
``numpy.random.Generator`` owned by an object or passed in: a seed reproduces a
run bit for bit.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

__version__ = "0.1.0"

__all__ = [
    # 0. Errors and checks
    "NavmemError", "check_range", "check_choice", "check_flag", "check_rng", "one_line", "VARIANT_KINDS",
    "VARIANTS", "register_variant", "variant",
    # 1. Map
    "MapSettings", "TILES", "ASCII_TILES", "EMPTY_TILE", "REGION_KINDS", "SIDE_HEADING", "OPPOSITE_SIDE",
    "SIDE_NAMES", "RELATIVE_EXITS", "relative_side", "exit_side", "PALETTES", "MAX_MAP_BYTES", "MAX_MAP_TILES",
    "MapError", "Region", "natural_order", "Map", "parse_map", "bundled_dir", "bundled_maps", "load_map",
    "OPENING_CLASSES", "class_of_region", "classes_of_region",
    # 2. World and robot
    "Pose", "ACTIONS", "ACTION_NAMES", "CONTACT_CLASSES", "NO_CONTACT", "CONTACT_BORDERS", "class_of_contact",
    "RobotSettings", "differential_drive", "wrap_angle", "integrate_pose", "Step", "World",
    # 3. Stereo cameras
    "CameraSettings", "RayHits", "cast_rays", "StereoView", "TEXTURE_SIZE", "wall_texture", "split_rgb",
    "grey_levels", "StereoCameras",
    # 4. Processing Image Module
    "two_nearest", "in_window", "lvq1_update", "lvq2_update", "linear_rate", "fit_scaling", "knn_correct",
    "init_class_balanced", "train_codebooks", "LVQNetwork", "fit_lvq_networks", "vq_update", "KohonenVQ",
    "LAYER2_INPUTS", "RegionSettings", "PLANE_NAMES", "image_planes", "RegionClassifier", "ViewSettings",
    "column_disparities", "depth_from_disparity", "distance_profiles", "true_profiles", "ViewClassifier",
    "ProcessingImageModule",
    # 5. Learning core
    "EXPLORATION_SCHEDULES", "LearningSettings", "q_target", "q_update", "smdp_update", "greedy_action",
    "exploration_rate", "nonzero_fraction", "choose_action", "Update", "trace_recorder", "DynaModel", "new_model",
    "dyna_q_step",
    # 6. Memory
    "turned_angle_class", "TurnedAngle", "places", "start_belief", "place_moves", "belief_predict", "belief_move",
    "observation_model", "belief_update", "belief_entropy", "expected_entropy", "information_move", "PlaceBelief",
    # 7. Behaviours
    "SIGHT", "BLIND", "SIGHT_AND_MEMORY", "BEHAVIOUR_INPUTS", "BEHAVIOUR_ENTRIES", "BEHAVIOUR_EXITS",
    "BEHAVIOUR_ENDS", "DEFAULT_REWARDS", "PAPER_REWARDS", "MAX_REWARD", "REWARD_SETS", "REWARD_SET_NAMES",
    "DEFAULT_TIMEOUT", "BehaviourError", "Behaviour", "behaviour_declaration", "check_behaviour",
    "BehaviourRegistry", "behaviour_registry", "as_behaviour",
    # 8. Coordinator
    "entry_behind", "behaviour_fits", "scenarios", "entry_pose", "wall_pose",
    "GroundTruthPerception", "PIMPerception", "BehaviourSettings", "behaviour_rewards", "new_q_table",
    "behaviour_state", "Activation", "LoopBreaker", "Moment", "hold_action", "decision_reward",
    "activation_ending", "run_activation", "SUCCESS_OUTCOMES", "BehaviourLearner", "train_behaviour",
    "frame_vote", "REGION_LOOKS", "CoordinatorSettings", "Task", "Coordinator",
]


# =============================================================================
# 0. Errors and checks
# =============================================================================
# What every part below refuses bad input with, and the seam where the lab's
# experiment variants plug in.


class NavmemError(ValueError):
    """A mistake a user can make: a bad option, a bad pose, a bad file."""


def _number(v) -> str:
    """A bound as a person writes it, and exactly: 100000 (not 1e+05), 0.5, 3.141592653589793."""
    return str(int(v)) if isinstance(v, (int, np.integer)) or float(v).is_integer() else repr(float(v))


def check_range(owner: str, name: str, value, low=None, high=None, *,
                 low_open=False, high_open=False, integer=False):
    """Refuse ``value`` unless it is a finite number (an integer if asked) with low <= value <= high,
    naming the field and the range."""
    kinds = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    right_type = isinstance(value, kinds) and not isinstance(value, (bool, np.bool_))
    ok = (right_type and (isinstance(value, (int, np.integer)) or math.isfinite(value))
          and (low is None or (value > low if low_open else value >= low))
          and (high is None or (value < high if high_open else value <= high)))
    if not ok:
        lo = "(-inf" if low is None else ("(" if low_open else "[") + _number(low)
        hi = "inf)" if high is None else _number(high) + (")" if high_open else "]")
        kind = "an integer" if integer else "a number"
        problem = "is out of range" if right_type else f"is not {kind} ({type(value).__name__})"
        raise NavmemError(f"{owner}.{name} = {value!r} {problem}: it must be {kind} in {lo}, {hi}")


def check_choice(owner: str, name: str, value, choices) -> None:
    """Refuse ``value`` unless it is one of ``choices``, listing them."""
    if value not in choices:
        raise NavmemError(f"{owner}.{name} = {value!r} is not one of " + ", ".join(map(repr, choices)))


def check_flag(owner: str, name: str, value) -> None:
    """Refuse anything but True or False (a "yes" or a 1 is a mistake, not a switch)."""
    if not isinstance(value, (bool, np.bool_)):
        raise NavmemError(f"{owner}.{name} = {value!r} is not a switch ({type(value).__name__}): "
                          "it must be True or False")


def check_rng(rng) -> None:
    """Refuse an rng that is not a numpy.random.Generator."""
    if not isinstance(rng, np.random.Generator):
        raise NavmemError(f"rng must be a numpy.random.Generator, e.g. np.random.default_rng(0), "
                          f"not {type(rng).__name__}: navmem keeps no global random state")


def one_line(err) -> str:
    """An exception's message on one line, and not too long for one (for an error that names another)."""
    text = " ".join(str(err).split())
    return text if len(text) <= 300 else text[:297] + "..."


# -- The variants seam -----------------------------------------------------------
# Where the paper fixes a rule, an experiment may want another. Each such place
# looks its rule up by name in VARIANTS: navmem registers the paper's rules beside
# their code; the lab and a course register theirs the same way.

VARIANT_KINDS = {
    "codebook_rule": "step(m, labels, diff, d2, y, alpha, state): one sample's step on B codebooks at once, "
                     "in place (train_codebooks, RegionSettings.placement)",
    "learning_rate": "rate(alpha0, t, T) -> the rate of step t of T (train_codebooks' schedule)",
    "planner": "new(settings) -> a DynaModel that plans (LearningSettings.planner)",
    "step_size": "alpha(alpha0, n, kappa) -> the step of a pair's n-th update (LearningSettings.step_size_power)",
}
"""The places a variant plugs into, and what an implementation of each is called with."""
VARIANTS = {kind: {} for kind in VARIANT_KINDS}
"""kind -> {name: implementation}: every rule registered for each place of VARIANT_KINDS."""


def register_variant(kind: str, name: str, implementation) -> None:
    """Make ``implementation`` the rule called ``name`` at the place ``kind`` (see VARIANT_KINDS)."""
    check_choice("register_variant", "kind", kind, tuple(VARIANT_KINDS))
    if not isinstance(name, str) or not name.isidentifier():
        raise NavmemError(f"register_variant: the name {name!r} is not a word (letters, digits and _)")
    if not callable(implementation):
        raise NavmemError(f"register_variant: the {kind} {name!r} is {type(implementation).__name__}, not a function")
    VARIANTS[kind][name] = implementation


def variant(kind: str, name: str, owner: str, but: tuple = ()):
    """The rule ``name`` registered at ``kind`` (any but those in ``but``); an error names ``owner``
    (who asked) and the rules there are."""
    rules = {key: rule for key, rule in VARIANTS[kind].items() if key not in but} if but else VARIANTS[kind]
    if not isinstance(name, str) or name not in rules:
        known = "is not one of " + ", ".join(map(repr, rules)) if rules else f"is no {kind} rule: none is registered"
        raise NavmemError(f"{owner} = {name!r} {known} (the lab registers its variants when it is "
                          "imported; register_variant adds one)")
    return rules[name]


# =============================================================================
# 1. Map
# =============================================================================
# A map is a text file with one character per region tile. Every tile is the
# same square region, "identical except for a translation or a rotation": the
# kinds differ only in which of their four sides are open. The compiler turns
# the tiles into an occupancy grid: each tile a block of cells_per_tile squared
# cells, a corridor of corridor_cells cells from its middle to each open side.


@dataclass(frozen=True)
class MapSettings:
    """Sizes of the compiled map (the paper gives none; these are our choices)."""

    cell_size: float = 0.2
    """Side of one occupancy-grid cell [m]. Walls are whole cells."""
    cells_per_tile: int = 9
    """Cells along each side of a region tile: a tile is 9 x 0.2 = 1.8 m."""
    corridor_cells: int = 5
    """Width of every corridor in cells (1.0 m): room for a 0.3 m robot to turn."""
    wall_height: float = 0.5
    """Height of the walls [m]; the cameras sit at half of it by default."""

    def __post_init__(self):
        check_range("MapSettings", "cell_size", self.cell_size, 0.0, 10.0, low_open=True)
        check_range("MapSettings", "cells_per_tile", self.cells_per_tile, 3, 64, integer=True)
        check_range("MapSettings", "corridor_cells", self.corridor_cells, 1, self.cells_per_tile - 2, integer=True)
        if (self.cells_per_tile - self.corridor_cells) % 2:
            raise NavmemError(
                f"MapSettings.corridor_cells = {self.corridor_cells} cannot sit in the middle of "
                f"cells_per_tile = {self.cells_per_tile}: their difference must be even")
        check_range("MapSettings", "wall_height", self.wall_height, 0.0, 100.0, low_open=True)

    @property
    def tile_size(self) -> float:
        """Side of one region tile [m]."""
        return self.cells_per_tile * self.cell_size


#: Tile characters: the kind of region and the open sides (N, E, S, W) of each.
TILES = {
    "─": ("corridor", "EW"), "│": ("corridor", "NS"),
    "┌": ("curve", "ES"), "┐": ("curve", "SW"), "└": ("curve", "NE"), "┘": ("curve", "NW"),
    "├": ("three_way", "NES"), "┤": ("three_way", "NSW"),
    "┬": ("three_way", "ESW"), "┴": ("three_way", "NEW"),
    "┼": ("four_way", "NESW"),
    "╵": ("dead_end", "N"), "╶": ("dead_end", "E"), "╷": ("dead_end", "S"), "╴": ("dead_end", "W"),
}
# A dead end (a corridor closed at one end, open on one side only) is not in the paper: its maze has
# none. A bigger maze needs them, and the robot needs a behaviour that turns back (behaviours/turn_back.py).
#: An ASCII spelling for each tile, for editors without box-drawing characters:
#: F 7 L J look like the corners they stand for, E and 3 like the side-T's; a dead end is
#: written by the side it opens to, as a cup or a bracket: u (open north), n (south), [ (east), ] (west).
ASCII_TILES = {"-": "─", "|": "│", "F": "┌", "7": "┐", "L": "└", "J": "┘",
               "E": "├", "3": "┤", "T": "┬", "^": "┴", "+": "┼",
               "u": "╵", "[": "╶", "n": "╷", "]": "╴"}
EMPTY_TILE = "."          #: The character of a place with no region (no tile) in a layout.
REGION_KINDS = ("corridor", "curve", "three_way", "four_way", "dead_end")   #: The kinds of region of TILES.


SIDE_HEADING = {"E": 0.0, "N": math.pi / 2, "W": math.pi, "S": -math.pi / 2}   #: Heading out of a side [rad].
_STEP = {"N": (0, -1), "E": (1, 0), "S": (0, 1), "W": (-1, 0)}   # (d column, d row) in the text
OPPOSITE_SIDE = {"N": "S", "S": "N", "E": "W", "W": "E"}
"""The side across a region from each side: a robot leaving by one enters the next region by this one."""
SIDE_NAMES = {"N": "north", "E": "east", "S": "south", "W": "west"}   #: Each side's name in words.
RELATIVE_EXITS = ("left", "straight", "right", "back")
"""The sides of a tile as a robot that came in knows them, without a compass: back is the way it came."""
_LEFT_OF = {"N": "W", "W": "S", "S": "E", "E": "N"}                            # travelling N, left is W


def relative_side(entry: str, side: str) -> str:
    """Where ``side`` of a tile is for a robot that came in by ``entry``: straight, left, right or back."""
    ahead = OPPOSITE_SIDE[entry]
    return {ahead: "straight", _LEFT_OF[ahead]: "left", OPPOSITE_SIDE[_LEFT_OF[ahead]]: "right", entry: "back"}[side]


def exit_side(entry: str, exit: str) -> str:
    """The side of a tile that a robot which came in by ``entry`` leaves by going ``exit`` (RELATIVE_EXITS);
    a side (N, E, S, W: the compass variant) is itself. The inverse of relative_side."""
    if exit in OPPOSITE_SIDE:
        return exit
    if exit not in RELATIVE_EXITS or entry not in OPPOSITE_SIDE:
        raise NavmemError(f"an exit is one of {', '.join(RELATIVE_EXITS)} (or a side N, E, S, W), not {exit!r}")
    return next(side for side in "NESW" if relative_side(entry, side) == exit)
_BLOCKS = ("layout", "labels", "palettes")

#: Wall palettes: three colours each (base, stripe, band). Regions look alike
#: except for their palette, as the paper's regions are alike except for a
#: translation or a rotation; a map may give every region the same palette to
#: make the senses ambiguous on purpose (maps/tmaze.txt).
PALETTES = {
    "brick": ((178, 74, 52), (120, 40, 30), (222, 170, 140)),
    "sand": ((222, 196, 140), (160, 130, 80), (250, 240, 210)),
    "moss": ((92, 140, 64), (40, 80, 30), (190, 220, 150)),
    "sky": ((96, 160, 222), (40, 90, 160), (210, 230, 250)),
    "plum": ((130, 60, 130), (70, 20, 80), (220, 170, 220)),
    "slate": ((90, 100, 120), (40, 45, 60), (170, 180, 200)),
    "rust": ((190, 100, 30), (110, 50, 10), (240, 190, 120)),
    "mint": ((140, 220, 180), (60, 150, 110), (230, 250, 240)),
    "ochre": ((200, 150, 30), (130, 90, 10), (240, 220, 140)),
    "teal": ((30, 140, 140), (10, 70, 80), (150, 220, 220)),
    "rose": ((230, 130, 160), (160, 60, 90), (250, 210, 220)),
    "olive": ((130, 130, 40), (70, 70, 10), (210, 210, 130)),
    "navy": ((40, 50, 130), (15, 20, 70), (150, 160, 230)),
    "coral": ((250, 120, 90), (180, 60, 40), (255, 200, 180)),
    "lilac": ((180, 150, 230), (110, 80, 170), (235, 225, 250)),
    "amber": ((250, 180, 40), (180, 110, 0), (255, 230, 150)),
    "jade": ((40, 170, 100), (10, 100, 50), (170, 240, 200)),
    "steel": ((150, 160, 170), (90, 100, 110), (220, 225, 230)),
    "cocoa": ((110, 70, 50), (60, 35, 20), (190, 150, 120)),
    "lemon": ((240, 230, 90), (170, 160, 30), (255, 250, 200)),
    "stone": ((128, 128, 128), (80, 80, 80), (200, 200, 200)),
}
_DEFAULT_PALETTES = tuple(name for name in PALETTES if name != "stone")
MAX_MAP_BYTES = 1_000_000
"""The longest map text [characters, or bytes of a file]: the paper's map has 250; a longer file is not a map."""
MAX_MAP_TILES = 10_000
"""The most tiles a layout may have (100 x 100, 180 m across): a bound on the compiler's time and
memory (docs/guide/maps.rst)."""
_TILE_HELP = ("tiles are " + " ".join(TILES) + " (ASCII " + " ".join(ASCII_TILES)
              + ") and '.' for no tile")


class MapError(NavmemError):
    """A malformed map, located by file, line and column (both from 1)."""

    def __init__(self, source: str, line: int | None, column: int | None, message: str):
        self.source, self.line, self.column, self.message = source, line, column, message
        where = source
        if line is not None:
            where += f", line {line}" + (f", column {column}" if column is not None else "")
        super().__init__(f"{where}: {message}")

    def __reduce__(self):                   # so that one raised in a worker process comes back whole
        return MapError, (self.source, self.line, self.column, self.message)


@dataclass(frozen=True)
class Region:
    """One region tile of a map: its label, kind, place and wall palette."""

    label: str
    """The region's name in the map's labels block (the paper numbers them 1..18)."""
    kind: str
    """One of 'corridor', 'curve', 'three_way', 'four_way', 'dead_end' (REGION_KINDS)."""
    tile: str
    """The box-drawing character of the tile."""
    row: int
    """Row of the tile in the map text, from 0 at the top."""
    col: int
    """Column of the tile in the map text, from 0 at the left."""
    openings: str
    """Open sides, a subset of 'NESW'."""
    palette: str
    """Name of the wall palette (a key of PALETTES)."""
    index: int
    """Position of the region in Map.regions (reading order)."""
    centre: tuple
    """Centre of the tile (x, y) [m]."""

    def __repr__(self):
        return f"Region({self.label!r}, {self.kind}, tile {self.tile!r} at row {self.row} col {self.col})"


def natural_order(label: str):
    """Sort key that puts '2' before '10' (only ASCII digits count: int('²') fails)."""
    return (0, int(label), "") if label.isascii() and label.isdigit() else (1, 0, label)


class Map:
    """A compiled map: region tiles, their occupancy grid and wall palettes; ``load_map("paper")``
    or ``parse_map(text)`` builds one. ``grid`` (H, W) uint8: 1 for a wall cell, 0 for floor;
    ``grid[iy, ix]`` is the cell [ix*c, (ix+1)*c) x [iy*c, (iy+1)*c), c = settings.cell_size, iy
    from the south. ``palette_index`` (H, W): every cell's palette; ``regions``: in reading order.
    """

    def __init__(self, name, source, tiles, labels, palettes, settings, positions):
        self.name, self.source, self.settings = name, source, settings
        self.tiles = tuple("".join(row) for row in tiles)
        self.rows, self.cols = len(tiles), len(tiles[0])
        n, c, s = settings.cells_per_tile, settings.corridor_cells, settings.cell_size
        self.palettes = tuple(dict.fromkeys(list(palettes.values()) + ["stone"]))
        self.grid = np.ones((self.rows * n, self.cols * n), dtype=np.uint8)
        self.palette_index = np.full(self.grid.shape, self.palettes.index("stone"), dtype=np.int32)
        self._tile_region = np.full((self.rows, self.cols), -1, dtype=np.int32)  # [ty, tx], ty from south
        regions = []
        w = (n - c) // 2    # wall thickness beside a corridor [cells]
        for r, row in enumerate(tiles):
            for q, ch in enumerate(row):
                if ch == EMPTY_TILE:
                    continue
                kind, openings = TILES[ch]
                ty = self.rows - 1 - r
                block = np.ones((n, n), dtype=np.uint8)        # local [iy, ix], iy from south
                block[w:w + c, w:w + c] = 0
                if "N" in openings:
                    block[w + c:, w:w + c] = 0
                if "S" in openings:
                    block[:w, w:w + c] = 0
                if "E" in openings:
                    block[w:w + c, w + c:] = 0
                if "W" in openings:
                    block[w:w + c, :w] = 0
                self.grid[ty * n:(ty + 1) * n, q * n:(q + 1) * n] = block
                label = labels[r][q]
                self.palette_index[ty * n:(ty + 1) * n, q * n:(q + 1) * n] = self.palettes.index(palettes[label])
                self._tile_region[ty, q] = len(regions)
                centre = ((q + 0.5) * n * s, (ty + 0.5) * n * s)
                regions.append(Region(label, kind, ch, r, q, openings, palettes[label], len(regions), centre))
        self.regions = tuple(regions)
        self._by_label = {reg.label: reg for reg in regions}
        self.positions = positions        # (row, col) -> (line, column) of the tile in the text

    # -- sizes and lookups ---------------------------------------------------
    @property
    def width(self) -> float:
        """Extent of the map along x [m]."""
        return self.grid.shape[1] * self.settings.cell_size

    @property
    def height(self) -> float:
        """Extent of the map along y [m]."""
        return self.grid.shape[0] * self.settings.cell_size

    @property
    def labels(self) -> tuple:
        """Region labels in reading order."""
        return tuple(reg.label for reg in self.regions)

    def region(self, label) -> Region:
        """The region with this label (``str`` or ``int``)."""
        try:
            return self._by_label[str(label)]
        except KeyError:
            raise NavmemError(f"map {self.name!r} has no region {str(label)!r}; its labels are "
                              + ", ".join(sorted(self.labels, key=natural_order))) from None

    def region_at(self, x: float, y: float) -> Region | None:
        """The region whose tile contains the point (x, y) [m], or None off the regions."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        ts = self.settings.tile_size
        tx, ty = math.floor(x / ts), math.floor(y / ts)
        if 0 <= tx < self.cols and 0 <= ty < self.rows:
            k = self._tile_region[ty, tx]
            return self.regions[k] if k >= 0 else None
        return None

    def is_wall(self, x: float, y: float) -> bool:
        """True where the point (x, y) [m] is inside a wall cell or off the map."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return True
        c = self.settings.cell_size
        ix, iy = math.floor(x / c), math.floor(y / c)
        if 0 <= iy < self.grid.shape[0] and 0 <= ix < self.grid.shape[1]:
            return bool(self.grid[iy, ix])
        return True

    def neighbours(self, region) -> dict:
        """The regions next to ``region`` through its open sides: {'N': Region, ...}."""
        reg = region if isinstance(region, Region) else self.region(region)
        out = {}
        for side in reg.openings:
            dq, dr = _STEP[side]
            ty = self.rows - 1 - (reg.row + dr)
            out[side] = self.regions[self._tile_region[ty, reg.col + dq]]
        return out

    def side_towards(self, region, other) -> str | None:
        """The side of ``region`` that opens onto region ``other``: N, E, S or W; None if not neighbours."""
        there = other if isinstance(other, Region) else self.region(other)
        return next((side for side, n in self.neighbours(region).items() if n is there), None)

    def region_graph(self) -> dict:
        """Adjacency of the regions: {label: [neighbour labels]} (a priori route knowledge)."""
        return {reg.label: [n.label for n in self.neighbours(reg).values()] for reg in self.regions}

    def hops(self, start) -> dict:
        """Number of region-to-region moves from ``start`` to every region it can reach."""
        graph, start = self.region_graph(), self.region(start).label
        dist, frontier = {start: 0}, [start]
        while frontier:
            nxt = []
            for lab in frontier:
                for nb in graph[lab]:
                    if nb not in dist:
                        dist[nb] = dist[lab] + 1
                        nxt.append(nb)
            frontier = nxt
        return dist

    def route(self, start, goal) -> list:
        """Shortest list of region labels from ``start`` to ``goal`` (breadth first)."""
        start, goal = self.region(start).label, self.region(goal).label
        graph, came, frontier = self.region_graph(), {start: None}, [start]
        while frontier and goal not in came:
            nxt = []
            for lab in frontier:
                for nb in graph[lab]:
                    if nb not in came:
                        came[nb] = lab
                        nxt.append(nb)
            frontier = nxt
        if goal not in came:
            raise NavmemError(f"map {self.name!r}: region {goal} cannot be reached from region {start}")
        path = [goal]
        while came[path[-1]] is not None:
            path.append(came[path[-1]])
        return path[::-1]

    def door(self, a, b) -> tuple:
        """Middle point (x, y) [m] of the open side shared by neighbouring regions a and b."""
        ra, rb = self.region(a), self.region(b)
        if rb not in self.neighbours(ra).values():
            raise NavmemError(f"regions {ra.label} and {rb.label} are not neighbours: no door joins them")
        return ((ra.centre[0] + rb.centre[0]) / 2, (ra.centre[1] + rb.centre[1]) / 2)

    def count(self) -> dict:
        """Number of regions of each kind."""
        return {kind: sum(r.kind == kind for r in self.regions) for kind in REGION_KINDS}

    def text(self) -> str:
        """The layout in box-drawing characters, one row per line."""
        return "\n".join(self.tiles)

    def __repr__(self):
        kinds = ", ".join(f"{n} {k}" for k, n in self.count().items() if n)
        return (f"Map({self.name!r}, {self.cols}x{self.rows} tiles of {self.settings.tile_size:g} m, "
                f"{len(self.regions)} regions: {kinds})")


def _strip_comment(line: str) -> str:
    return line.split("#", 1)[0].rstrip()


def _position(text, offset: int) -> tuple:
    """(line, column), both from 1, of the character (str) or byte (bytes) at ``offset``."""
    newline = "\n" if isinstance(text, str) else b"\n"
    start = text.rfind(newline, 0, offset) + 1
    before = text[start:offset]
    if isinstance(before, bytes):
        before = before.decode("utf-8", "replace")         # columns count characters, not bytes
    return text.count(newline, 0, offset) + 1, len(before) + 1


def _decode_map(data: bytes, source: str) -> str:
    """The text of a map file: UTF-8 (a byte order mark is skipped), or UTF-16 with its mark."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):        # UTF-16, as some editors save "Unicode" text
        try:
            return data.decode("utf-16")
        except UnicodeDecodeError as err:
            text = data[:err.start - err.start % 2].decode("utf-16")
            line, column = _position(text, len(text))
            raise MapError(source, line, column, "this UTF-16 text is damaged here (an unpaired "
                           "surrogate or an odd byte at the end); save the map as UTF-8") from None
    if b"\x00" in data:
        line, column = _position(data, data.index(0))
        raise MapError(source, line, column, f"this is binary data (a NUL byte at offset {data.index(0)}), "
                       "not a text map; a text map in UTF-16 needs its byte order mark, or save it as UTF-8")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line, column = _position(data, err.start)
        raise MapError(source, line, column, f"byte 0x{data[err.start]:02x} is not UTF-8 text; "
                       "save the map as UTF-8 (or use the ASCII tile spellings)") from None


def _parse_layout(block, source):
    rows = [r for r in block if r[1] is not None]
    if not rows:
        line, column = (block[0][0], block[0][2]) if block else (1, 1)   # after 'layout:', or the top
        raise MapError(source, line, column, "the map has no tiles; write at least one row of "
                       "tiles, e.g. 'F-7' / '|.|' / 'L-J' (" + _TILE_HELP + ")")
    tiles, positions = [], {}
    first_number, first_start, first = rows[0]
    for r, (number, start, line) in enumerate(rows):
        if (r + 1) * max(len(line), len(first)) > MAX_MAP_TILES:      # before the compiler fills memory
            raise MapError(source, number, start + 1, f"the layout grows past {MAX_MAP_TILES:,} tiles here "
                           f"(row {r + 1} of {len(line)} tiles): navmem maps are smaller than that")
        row = []
        for q, ch in enumerate(line):
            tile = ASCII_TILES.get(ch, ch)
            if tile not in TILES and tile != EMPTY_TILE:
                shown = "a space" if ch == " " else f"{ch!r} (U+{ord(ch):04X})"
                raise MapError(source, number, start + q + 1, f"found {shown}; " + _TILE_HELP)
            row.append(tile)
            positions[(r, q)] = (number, start + q + 1)
        if len(row) != len(first):
            raise MapError(source, number, start + min(len(row), len(first)) + 1,
                           f"this row has {len(row)} tiles but the first row (line {first_number}) has "
                           f"{len(first)}: every row needs the same number of tiles (pad with '.')")
        tiles.append(row)
    if all(t == EMPTY_TILE for row in tiles for t in row):
        raise MapError(source, first_number, first_start + 1, "the layout has only empty tiles ('.'); "
                       "a map needs at least one region tile")
    return tiles, positions


def _tokens(line, start):
    """Split on whitespace, keeping the 1-based column of every token."""
    out, q = [], 0
    for tok in line.split():
        q = line.index(tok, q)
        out.append((tok, start + q + 1))
        q += len(tok)
    return out


def _parse_labels(rows, tiles, positions, source):
    body = [r for r in rows if r[1] is not None]
    if not rows:      # no labels block: number the regions in reading order
        count, labels = 0, []
        for row in tiles:
            out = []
            for t in row:
                if t != EMPTY_TILE:
                    count += 1
                out.append(str(count) if t != EMPTY_TILE else None)
            labels.append(out)
        return labels
    if len(body) != len(tiles):       # point at the first row too many, or at the last row there is
        if len(body) > len(tiles):
            where, column = body[len(tiles)][0], body[len(tiles)][1] + 1
        else:
            where, column = (body[-1][0], body[-1][1] + 1) if body else (rows[0][0], rows[0][2])
        raise MapError(source, where, column, f"the labels block has {len(body)} rows but the layout has "
                       f"{len(tiles)}: give one row of labels per row of tiles ('.' for no tile)")
    labels, seen = [], {}
    for r, (number, start, line) in enumerate(body):
        tokens = _tokens(line, start)
        if len(tokens) != len(tiles[r]):
            raise MapError(source, number, tokens[-1][1] if tokens else None,
                           f"this row of labels has {len(tokens)} entries but row {r + 1} of the layout "
                           f"has {len(tiles[r])} tiles: one label per tile, '.' for no tile")
        out = []
        for q, (tok, col) in enumerate(tokens):
            tile = tiles[r][q]
            tl, tc = positions[(r, q)]
            if tile == EMPTY_TILE and tok != EMPTY_TILE:
                raise MapError(source, number, col, f"label {tok!r} is given for an empty tile "
                               f"('.' at line {tl}, column {tc}); write '.' here")
            if tile != EMPTY_TILE and tok == EMPTY_TILE:
                raise MapError(source, number, col, f"the tile {tile!r} at line {tl}, column {tc} has no "
                               "label; write its label here instead of '.'")
            if tok == "*":
                raise MapError(source, number, col, "'*' cannot be a label: it stands for every region "
                               "in the palettes block")
            if ":" in tok:
                raise MapError(source, number, col + tok.index(":"), f"label {tok!r} has a ':', which would "
                               "read as a block header in the palettes block; leave it out")
            if tok != EMPTY_TILE:
                if tok in seen:
                    raise MapError(source, number, col, f"label {tok!r} is given twice: first at line "
                                   f"{seen[tok][0]}, column {seen[tok][1]}; every region needs its own label")
                seen[tok] = (number, col)
            out.append(tok if tok != EMPTY_TILE else None)
        labels.append(out)
    return labels


def _parse_palettes(rows, tiles, labels, source):
    order = [lab for row in labels for lab in row if lab is not None]
    palettes = {lab: _DEFAULT_PALETTES[k % len(_DEFAULT_PALETTES)] for k, lab in enumerate(order)}
    given = {}
    for number, start, line in (r for r in rows if r[1] is not None):
        tokens = _tokens(line, start)
        if len(tokens) != 2:
            raise MapError(source, number, start + 1, f"expected 'LABEL PALETTE' (or '* PALETTE'), "
                           f"found {len(tokens)} words")
        (label, lcol), (palette, pcol) = tokens
        if palette not in PALETTES:
            raise MapError(source, number, pcol, f"unknown palette {palette!r}; the palettes are "
                           + ", ".join(PALETTES))
        if label in given:
            raise MapError(source, number, lcol, f"the palette of {label!r} is given twice: first at line "
                           f"{given[label][0]}, column {given[label][1]}")
        given[label] = (number, lcol)
        if label == "*":
            palettes = dict.fromkeys(palettes, palette)
        elif label in palettes:
            palettes[label] = palette
        else:
            raise MapError(source, number, lcol, f"no region is labelled {label!r}; the labels are "
                           + ", ".join(order))
    return palettes


def _check_joins(tiles, positions, source):
    """Every open side must meet an open side of the neighbouring tile."""
    rows, cols = len(tiles), len(tiles[0])
    for r in range(rows):
        for q in range(cols):
            tile = tiles[r][q]
            if tile == EMPTY_TILE:
                continue
            line, col = positions[(r, q)]
            for side in TILES[tile][1]:      # a closed side facing an open one is found from the open one
                dq, dr = _STEP[side]
                rr, qq = r + dr, q + dq
                if not (0 <= rr < rows and 0 <= qq < cols):
                    raise MapError(source, line, col, f"{tile!r} opens to the {SIDE_NAMES[side]}, off the "
                                   "edge of the map; close that side or add a tile beyond it")
                other, back = tiles[rr][qq], OPPOSITE_SIDE[side]
                if other == EMPTY_TILE or back not in TILES[other][1]:
                    ol, oc = positions[(rr, qq)]
                    fits = " ".join(t for t, (_, o) in TILES.items() if back in o)
                    raise MapError(source, line, col,
                                   f"{tile!r} opens to the {SIDE_NAMES[side]} but its neighbour {other!r} "
                                   f"(line {ol}, column {oc}) is closed towards it; a tile there that opens "
                                   f"to the {SIDE_NAMES[back]} is one of {fits}")


def parse_map(text, name: str = "map", source: str | None = None, settings: MapSettings | None = None) -> Map:
    """Compile the text of a map into a Map.

    The format, one block after another (``#`` starts a comment)::

        layout:          # optional header: the tiles, one character each
        F-7              # (box-drawing ─ │ ┌ ┐ └ ┘ ├ ┤ ┬ ┴ ┼, dead ends ╵ ╶ ╷ ╴,
        |.|              #  or their ASCII spelling - | F 7 L J E 3 T ^ + u [ n ];
        L-J              #  '.' is no tile)
        labels:          # optional: one label per tile, '.' for no tile
        1 2 3
        8 . 4
        7 6 5
        palettes:        # optional: LABEL PALETTE, or '*' PALETTE for all
        * stone
        2 brick

    Without labels the regions are numbered 1, 2, ... in reading order; without palettes every
    region gets its own. ``text`` is a str, or UTF-8 (or UTF-16 with a BOM) bytes. Raises MapError,
    naming the line and column, for anything malformed or too large (MAX_MAP_BYTES, MAX_MAP_TILES).
    """
    source = source or f"<{name}>"
    settings = settings or MapSettings()
    if isinstance(text, os.PathLike):
        raise NavmemError(f"parse_map takes the text of a map; to read the file {os.fspath(text)!r} "
                          "use load_map(path)")
    if not isinstance(text, (str, bytes, bytearray, memoryview)):
        raise NavmemError(f"parse_map takes the text of a map (str or bytes), not {type(text).__name__}")
    if len(text) > MAX_MAP_BYTES:                        # before decoding or splitting it
        line, column = _position(text if isinstance(text, str) else bytes(text), MAX_MAP_BYTES)
        raise MapError(source, line, column, f"the map goes on past {MAX_MAP_BYTES:,} "
                       f"{'characters' if isinstance(text, str) else 'bytes'}: a map is a small text file "
                       "(is this the right file?)")
    if not isinstance(text, str):
        text = _decode_map(bytes(text), source)
    # Only \n, \r\n and \r end a line, as in an editor (str.splitlines would also split on \f, \x1c, ...).
    text = text.lstrip("\ufeff").replace("\r\n", "\n").replace("\r", "\n")
    blocks = {b: [] for b in _BLOCKS}
    current = "layout"
    for number, raw in enumerate(text.split("\n"), start=1):
        line = _strip_comment(raw)
        if not line.strip():
            continue
        head = line.strip()
        word = head.split(":", 1)[0].strip()
        if ":" in head and word.isidentifier():
            column = raw.index(head) + 1
            block = word.lower()
            if block not in _BLOCKS:
                raise MapError(source, number, column, f"unknown block {word + ':'!r}; the blocks are "
                               + ", ".join(b + ":" for b in _BLOCKS))
            if head != word + ":":
                raise MapError(source, number, column, f"a block header stands alone on its line: write "
                               f"{word + ':'!r} and put what follows it on the next lines")
            if block == "layout" and any(blocks.values()):
                raise MapError(source, number, column, "'layout:' must come first, before any tiles "
                               "and before the labels: and palettes: blocks")
            if blocks[block]:
                raise MapError(source, number, column, f"block {head!r} appears twice")
            current = block
            blocks[block].append((number, None, column))   # header marker: line, no text, its column
            continue
        start = len(line) - len(line.lstrip())
        blocks[current].append((number, start, line.strip()))
    tiles, positions = _parse_layout(blocks["layout"], source)
    labels = _parse_labels(blocks["labels"], tiles, positions, source)
    palettes = _parse_palettes(blocks["palettes"], tiles, labels, source)
    _check_joins(tiles, positions, source)
    return Map(name, source, tiles, labels, palettes, settings, positions)


def bundled_dir(package: str, folder: str) -> Path:
    """The folder of bundled files: beside navmem.py in a checkout, else the installed package.

    A checkout is recognised by its setup.cfg: installed, navmem.py sits in
    site-packages, where a "maps" folder may well belong to somebody else.
    """
    root = Path(__file__).resolve().parent
    if (root / "setup.cfg").is_file() and (root / folder / "__init__.py").is_file():
        return root / folder
    try:
        mod = importlib.import_module(package)
    except ImportError:
        raise NavmemError(f"navmem's {folder} are missing: neither the package {package} nor "
                          f"{root / folder} exists; reinstall navmem") from None
    return Path(next(iter(mod.__path__)))


def bundled_maps() -> dict:
    """The maps that come with navmem: {name: path}."""
    folder = bundled_dir("navmem_maps", "maps")
    return {p.stem: p for p in sorted(folder.glob("*.txt"))}


def load_map(name_or_path, settings: MapSettings | None = None) -> Map:
    """Load a bundled map by name (``"paper"``) or any map file by path."""
    text = str(name_or_path)
    maps = bundled_maps()
    if text in maps and os.path.sep not in text:
        path = maps[text]
    else:
        path = Path(text).expanduser()
        if not path.exists():
            raise NavmemError(f"no map {text!r}: not a bundled map (" + ", ".join(maps)
                              + ") and no such file")
        if not path.is_file():
            raise NavmemError(f"{text!r} is not a regular file: a map is a text file")
    with open(path, "rb") as f:            # no more than the longest map: parse_map says where it ends
        data = f.read(MAX_MAP_BYTES + 1)
    return parse_map(data, name=path.stem, source=str(path), settings=settings)


# -- The class of region: what the views can tell on entering a region --------
# On alike regions the views cannot tell WHICH region the robot is in, only what
# it looks like on entering it, facing in: which of straight on, left and right
# are open ("curve left", "three-way left right", ...). The palette is part of the
# class where the map paints regions differently.

OPENING_CLASSES = {"": "dead end", "s": "corridor", "l": "curve left", "r": "curve right",
                   "lr": "three-way left right", "ls": "three-way straight left",
                   "rs": "three-way straight right", "lrs": "four-way"}
"""The class of region of an alike region, by its open sides seen on entering (l, r, s sorted)."""


def class_of_region(map: Map, region, entry: str) -> str:
    """What the views can tell of ``region`` entered by side ``entry`` (N, E, S or W), facing in.

    Which of straight on, left and right are open (OPENING_CLASSES), preceded by the palette's
    name when the map's regions are not all painted alike: "curve left", or "brick curve left".
    """
    reg = region if isinstance(region, Region) else map.region(region)
    if entry not in reg.openings:
        raise NavmemError(f"region {reg.label} has no opening on its {SIDE_NAMES.get(entry, repr(entry))} side "
                          f"to be entered by; its openings are " + ", ".join(reg.openings))
    ahead = "NESW".index(OPPOSITE_SIDE[entry])
    rel = {"NESW"[ahead]: "s", "NESW"[(ahead + 1) % 4]: "r", "NESW"[(ahead + 3) % 4]: "l"}
    name = OPENING_CLASSES["".join(sorted(rel[side] for side in reg.openings if side != entry))]
    return name if len({r.palette for r in map.regions}) == 1 else f"{reg.palette} {name}"


def classes_of_region(map: Map) -> tuple:
    """Every class of region the map has (class_of_region of each region and side), sorted."""
    return tuple(sorted({class_of_region(map, reg, side) for reg in map.regions for side in reg.openings}))


# =============================================================================
# 2. World and robot
# =============================================================================
# The robot is a disk with two driven wheels (a "differential guide, like a
# cart tank"). Each step it is given a pair of wheel speeds, turns them into a
# linear and an angular velocity, and moves along that arc for one time step,
# stopping short of any wall. Four contact sensors say which sides touch a wall.


class Pose(NamedTuple):
    """Where the robot is: x, y [m] and heading theta [rad], CCW from the east."""

    x: float
    y: float
    theta: float


#: The discrete actions: name -> (left wheel, right wheel) speed [m/s]. With the default robot a
#: forward step moves 3 cm, a curve 2.25 cm turning 3.4 degrees, a spin turns 6.9 degrees in place.
ACTIONS = {
    "forward": (0.30, 0.30),
    "curve_left": (0.15, 0.30),
    "curve_right": (0.30, 0.15),
    "spin_left": (-0.15, 0.15),
    "spin_right": (0.15, -0.15),
    "back": (-0.15, -0.15),
}
ACTION_NAMES = tuple(ACTIONS)   #: The actions' names, in the order of a Q-table's columns.

#: Class of contact: the four binary contact sensors synthesised into one value
#: 5..10, as in the paper (which does not give its mapping; this is ours).
CONTACT_CLASSES = {5: "none", 6: "front", 7: "left", 8: "right", 9: "back", 10: "two or more"}
NO_CONTACT = 5            #: The class of contact of a robot touching nothing

CONTACT_BORDERS = ((math.pi / 4, (0, 2)), (3 * math.pi / 4, (2, 1)),
                   (-3 * math.pi / 4, (1, 3)), (-math.pi / 4, (3, 0)))
"""The borders between the contact sensors' quarters, relative to the heading [rad], and the two
sensors beside each (0 front, 1 back, 2 left, 3 right)."""


def _segment_hits_box(x, y, dx, dy, x0, x1, y0, y1) -> bool:
    """Does the segment from (x, y) to (x + dx, y + dy) meet the box [x0, x1] x [y0, y1]? (slabs)"""
    lo, hi = 0.0, 1.0
    for p, d, a, b in ((x, dx, x0, x1), (y, dy, y0, y1)):
        if abs(d) < 1e-15:
            if p < a or p > b:
                return False
            continue
        t0, t1 = (a - p) / d, (b - p) / d
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
        if lo > hi:
            return False
    return True


def class_of_contact(front: bool, back: bool, left: bool, right: bool) -> int:
    """5 no contact, 6 front, 7 left, 8 right, 9 back, 10 two or more sensors."""
    n = front + back + left + right
    if n == 0:
        return NO_CONTACT
    if n > 1:
        return 10
    return 6 if front else 7 if left else 8 if right else 9


@dataclass(frozen=True)
class RobotSettings:
    """The robot's body and its clock (the paper gives none; these are our choices)."""

    radius: float = 0.15
    """Radius of the disk-shaped body [m]: 0.3 m across, in a 1.0 m corridor."""
    wheel_base: float = 0.25
    """Distance between the two wheels [m]; sets how fast a speed difference turns."""
    dt: float = 0.1
    """Time step [s]; the largest move of a step must stay below half a cell."""
    contact_margin: float = 0.01
    """A contact sensor fires when a wall is closer than this to the body [m]."""

    def __post_init__(self):
        check_range("RobotSettings", "radius", self.radius, 0.0, None, low_open=True)
        check_range("RobotSettings", "wheel_base", self.wheel_base, 0.0, None, low_open=True)
        check_range("RobotSettings", "dt", self.dt, 0.0, 1.0, low_open=True)
        check_range("RobotSettings", "contact_margin", self.contact_margin, 0.0, self.radius, low_open=True)


def differential_drive(v_left: float, v_right: float, wheel_base: float) -> tuple:
    """Wheel speeds [m/s] -> (linear velocity v [m/s], angular velocity omega [rad/s]).

    v = (v_left + v_right) / 2,   omega = (v_right - v_left) / wheel_base
    """
    return (v_left + v_right) / 2.0, (v_right - v_left) / wheel_base


def wrap_angle(a: float) -> float:
    """Angle in [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def integrate_pose(pose: Pose, v: float, omega: float, dt: float) -> Pose:
    """Move along the arc of constant v [m/s] and omega [rad/s] for dt [s] (exactly)."""
    x, y, th = pose
    if abs(omega) < 1e-12:
        return Pose(x + v * dt * math.cos(th), y + v * dt * math.sin(th), th)
    th2, r = th + omega * dt, v / omega                # the arc's end heading and its radius
    return Pose(x + r * (math.sin(th2) - math.sin(th)), y - r * (math.cos(th2) - math.cos(th)), wrap_angle(th2))


class Step(NamedTuple):
    """What one step did and what the robot felt afterwards."""

    pose: Pose
    rotation: float
    """Heading change of the step [rad] (positive = to the left); the turned-angle memory sums it."""
    distance: float
    """Straight-line distance between the centre's start and end [m] (not the arc length)."""
    blocked: bool
    """True when a wall stopped the move short."""
    contacts: tuple
    """Contact sensors (front, back, left, right), each True or False."""
    class_of_contact: int
    """5 none, 6 front, 7 left, 8 right, 9 back, 10 two or more (see CONTACT_CLASSES)."""


class World:
    """A map, a robot on it and its sensors.

    >>> world = World(load_map("loop"), seed=0)
    >>> step = world.step("forward")       # or an index into ACTION_NAMES

    The robot never enters a wall: a move that would touch one stops at it and slides along it
    with what is left of the move, while turning still happens. ``map``: a Map or the name/path of
    one; ``seed`` seeds the world's own generator (random start poses); ``pose``: the start pose
    (x, y, theta), by default a random free one.
    """

    def __init__(self, map, robot: RobotSettings | None = None, camera: CameraSettings | None = None,
                 seed=None, pose=None):
        self.map = map if isinstance(map, Map) else load_map(map)
        self.robot = robot or RobotSettings()
        self.rng = np.random.default_rng(seed)
        ms = self.map.settings
        if 2 * self.robot.radius >= ms.corridor_cells * ms.cell_size:
            raise NavmemError(f"RobotSettings.radius = {self.robot.radius} m does not fit the corridors "
                              f"({ms.corridor_cells * ms.cell_size:g} m wide): it must be below "
                              f"{ms.corridor_cells * ms.cell_size / 2:g} m")
        fastest = max(max(abs(a), abs(b)) for a, b in ACTIONS.values())
        if fastest * self.robot.dt >= ms.cell_size / 2:
            raise NavmemError(f"RobotSettings.dt = {self.robot.dt} s lets the robot move "
                              f"{fastest * self.robot.dt:g} m in a step: it must move less than half a "
                              f"cell ({ms.cell_size / 2:g} m), so dt < {ms.cell_size / 2 / fastest:g}")
        self._rows = [bytes(row) for row in self.map.grid]      # pure-Python lookups are fastest here
        self._cell = ms.cell_size
        self.moves = [differential_drive(a, b, self.robot.wheel_base) for a, b in ACTIONS.values()]
        """(v [m/s], omega [rad/s]) of every action, in ACTION_NAMES' order."""
        self._cameras = None
        self._camera_settings = camera
        self.pose = None
        self.reset(pose)

    # -- poses -----------------------------------------------------------
    def is_free(self, x: float, y: float) -> bool:
        """True where the robot's disk centred at (x, y) [m] touches no wall."""
        return self.is_clear(x, y, self.robot.radius)

    def is_clear(self, x: float, y: float, r: float) -> bool:
        """True where a disk of radius r [m] centred at (x, y) touches no wall (the robot's body: is_free)."""
        c, rows = self._cell, self._rows
        r2 = r * r
        for iy in range(math.floor((y - r) / c), math.floor((y + r) / c) + 1):
            if iy < 0 or iy >= len(rows):
                return False
            row = rows[iy]
            y0, y1 = iy * c, (iy + 1) * c
            dy = y0 - y if y < y0 else (y - y1 if y > y1 else 0.0)
            for ix in range(math.floor((x - r) / c), math.floor((x + r) / c) + 1):
                if ix < 0 or ix >= len(row):
                    return False
                if row[ix]:
                    x0, x1 = ix * c, (ix + 1) * c
                    dx = x0 - x if x < x0 else (x - x1 if x > x1 else 0.0)
                    if dx * dx + dy * dy < r2:
                        return False
        return True

    def clearance(self, limit: float = 1.0) -> float:
        """Distance from the robot's body to the nearest wall [m], up to ``limit``."""
        x, y, _ = self.pose
        c, rows, best = self._cell, self._rows, limit + self.robot.radius
        for iy in range(math.floor((y - best) / c), math.floor((y + best) / c) + 1):
            for ix in range(math.floor((x - best) / c), math.floor((x + best) / c) + 1):
                if 0 <= iy < len(rows) and 0 <= ix < len(rows[iy]) and not rows[iy][ix]:
                    continue
                px = min(max(x, ix * c), (ix + 1) * c)
                py = min(max(y, iy * c), (iy + 1) * c)
                best = min(best, math.hypot(px - x, py - y))
        return best - self.robot.radius

    def random_pose(self, region=None, rng=None, margin: float = 0.0) -> Pose:
        """A random free pose: a region drawn uniformly (or the one given), then a uniform
        free point in its tile at least ``margin`` [m] from the tile's border, and a uniform
        heading. ``margin`` = the robot's radius keeps its whole body in the region."""
        rng = self.rng if rng is None else rng
        ts = self.map.settings.tile_size
        check_range("random_pose", "margin", margin, 0.0, ts / 2, high_open=True)
        for _ in range(10000):
            reg = (self.map.region(region) if region is not None
                   else self.map.regions[rng.integers(len(self.map.regions))])
            x = reg.col * ts + margin + rng.random() * (ts - 2 * margin)
            y = (self.map.rows - 1 - reg.row) * ts + margin + rng.random() * (ts - 2 * margin)
            if self.is_free(x, y):
                return Pose(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        raise NavmemError("found no free pose in 10000 tries: the robot is too large for the map")

    def reset(self, pose=None, region=None) -> Pose:
        """Put the robot at ``pose`` (x, y, theta) or at a random free pose (in ``region``)."""
        if pose is None:
            pose = self.random_pose(region)
        else:
            try:
                x, y, th = (float(v) for v in pose)
            except (TypeError, ValueError):
                raise NavmemError(f"a pose is three numbers (x [m], y [m], theta [rad]), not {pose!r}") from None
            if not all(math.isfinite(v) for v in (x, y, th)):
                raise NavmemError(f"pose {tuple(pose)} is not finite")
            if abs(th) > 4 * math.pi:
                raise NavmemError(f"pose heading {th:g} is far outside ±2π: theta is in radians, and "
                                  f"{th:g} degrees is {math.radians(th):.4f} (math.radians({th:g}))")
            if not (0 <= x <= self.map.width and 0 <= y <= self.map.height and self.is_free(x, y)):
                raise NavmemError(
                    f"pose ({x:g}, {y:g}) is off the map, inside a wall or closer than the robot's radius "
                    f"({self.robot.radius:g} m) to one; free poses are on the corridors, e.g. a region "
                    f"centre such as {self.map.regions[0].centre[0]:g}, {self.map.regions[0].centre[1]:g} "
                    f"(the map spans x 0 to {self.map.width:g} m, y 0 to {self.map.height:g} m)")
            pose = Pose(x, y, wrap_angle(th))
        self.pose = pose
        return pose

    # -- the step ------------------------------------------------------------
    def action_index(self, action) -> int:
        """Index of an action given by name or index."""
        if isinstance(action, str):
            try:
                return ACTION_NAMES.index(action)
            except ValueError:
                raise NavmemError(f"unknown action {action!r}; the actions are "
                                  + ", ".join(ACTION_NAMES)) from None
        if isinstance(action, (int, np.integer)) and not isinstance(action, bool) \
                and 0 <= action < len(ACTION_NAMES):
            return int(action)
        raise NavmemError(f"action {action!r} is not an action name ({', '.join(ACTION_NAMES)}) "
                          f"nor an index 0..{len(ACTION_NAMES) - 1}")

    def step(self, action) -> Step:
        """Drive one time step with the named wheel-speed pair; never enters a wall."""
        v, omega = self.moves[self.action_index(action)]
        dt, r = self.robot.dt, self.robot.radius
        start = self.pose
        end = integrate_pose(start, v, omega, dt)
        blocked = not self.is_clear(end.x, end.y, r)
        if blocked:
            p = integrate_pose(start, v, omega, dt * self.clear_part(start, v, omega))
            x, y = p.x, p.y
            # Slide: what is left of the move, along each axis on its own (walls are axis-aligned).
            if self.is_clear(end.x, y, r):
                x = end.x
            if self.is_clear(x, end.y, r):
                y = end.y
            end = Pose(x, y, wrap_angle(start.theta + omega * dt))
        self.pose = end
        contacts = self.contacts()
        return Step(end, omega * dt, math.hypot(end.x - start.x, end.y - start.y), blocked,
                    contacts, class_of_contact(*contacts))

    def clear_part(self, start: Pose, v: float, omega: float) -> float:
        """The fraction of the step's arc that stays clear, as ten halvings find it (start is clear):
        a multiple of 2^-10."""
        dt, r = self.robot.dt, self.robot.radius
        lo, hi = 0.0, 1.0
        for _ in range(10):
            mid = (lo + hi) / 2
            p = integrate_pose(start, v, omega, dt * mid)
            if self.is_clear(p.x, p.y, r):
                lo = mid
            else:
                hi = mid
        return lo

    def contacts(self) -> tuple:
        """Contact sensors (front, back, left, right): a wall within contact_margin of that side.
        Each covers a quarter of the body (front: within 45 degrees of the heading). A wall cell
        touches a quarter when its nearest point is within reach = radius + contact_margin and in
        that quarter, or when it crosses one of the quarter's borders within reach (both quarters)."""
        x, y, th = self.pose
        reach = self.robot.radius + self.robot.contact_margin
        if self.is_clear(x, y, reach):              # nothing within reach: the usual, quick case
            return (False, False, False, False)
        c, rows = self._cell, self._rows
        fired = [False, False, False, False]      # front, back, left, right
        # The borders at +45, +135, -135 and -45 degrees, and the quarters on either side of each.
        borders = [(math.cos(th + a), math.sin(th + a), q) for a, q in CONTACT_BORDERS]
        for iy in range(math.floor((y - reach) / c), math.floor((y + reach) / c) + 1):
            for ix in range(math.floor((x - reach) / c), math.floor((x + reach) / c) + 1):
                if 0 <= iy < len(rows) and 0 <= ix < len(rows[iy]) and not rows[iy][ix]:
                    continue
                x0, x1, y0, y1 = ix * c, (ix + 1) * c, iy * c, (iy + 1) * c
                px, py = min(max(x, x0), x1), min(max(y, y0), y1)     # nearest point of the cell
                if (px - x) ** 2 + (py - y) ** 2 >= reach * reach:
                    continue
                b = wrap_angle(math.atan2(py - y, px - x) - th)
                fired[0 if abs(b) <= math.pi / 4 else 1 if abs(b) >= 3 * math.pi / 4 else 2 if b > 0 else 3] = True
                for ux, uy, (qa, qb) in borders:
                    if _segment_hits_box(x, y, reach * ux, reach * uy, x0, x1, y0, y1):
                        fired[qa] = fired[qb] = True
        return tuple(fired)

    @property
    def class_of_contact(self) -> int:
        """The paper's class of contact (5..10) of the current pose."""
        return class_of_contact(*self.contacts())

    @property
    def region(self) -> Region | None:
        """The true region (ground truth) of the current pose."""
        return self.map.region_at(self.pose.x, self.pose.y)

    # -- seeing ----------------------------------------------------------------
    @property
    def cameras(self) -> StereoCameras:
        """The robot's stereo cameras (built on first use)."""
        if self._cameras is None:
            self._cameras = StereoCameras(self.map, self._camera_settings)
        return self._cameras

    def see(self) -> StereoView:
        """Both camera images (100x100 RGB) and their depth per column, at the current pose."""
        return self.cameras.render(self.pose)

    def __repr__(self):
        reg = self.region
        x, y, th = self.pose
        return (f"World({self.map.name!r}, pose=({x:.2f} m, {y:.2f} m, {math.degrees(th):.1f} deg), "
                f"region={reg.label if reg else None!r}, contact={self.class_of_contact})")


# =============================================================================
# 3. Stereo cameras
# =============================================================================
# Two parallel pinhole cameras a baseline apart, looking along the heading.
# A raycaster (as in the old first-person games) finds for every image column
# the first wall cell along the ray; the wall's height on screen follows from
# its perpendicular distance, so straight walls look straight (no fisheye).


@dataclass(frozen=True)
class CameraSettings:
    """The stereo cameras (the paper says only "very close to each other")."""

    width: int = 100
    """Image width [px], as in the paper."""
    height: int = 100
    """Image height [px], as in the paper."""
    fov: float = math.radians(90.0)
    """Horizontal field of view [rad], in (0, pi) (docs/guide/pim.rst, "How the defaults were chosen")."""
    baseline: float = 0.1
    """Distance between the two cameras [m], > 0: a wall at depth Z is seen at a disparity of
    focal_px·baseline/Z [px] between them."""
    camera_height: float = 0.1
    """Height of the cameras above the floor [m]: low, on a small robot (the walls are 0.5 m)."""
    reduced: int = 10
    """Side of the reduced image [px]: the paper's 10x10 bitmap."""
    floor_tint: float = 0.8
    """How much of its region's palette a floor takes (0 grey .. 1 the palette's base colour)."""
    ceiling_tint: float = 0.6
    """Likewise for the ceiling, with the palette's light band colour."""
    tilt: float = 0.0
    """How far the cameras look down [rad], 0 to 45 degrees, as a raycaster does it: the horizon moves
    up the image by focal_px·tan(tilt) rows (a y-shear), so walls stay vertical."""

    def __post_init__(self):
        check_range("CameraSettings", "width", self.width, 4, 4096, integer=True)
        check_range("CameraSettings", "height", self.height, 4, 4096, integer=True)
        check_range("CameraSettings", "fov", self.fov, 0.0, math.pi, low_open=True, high_open=True)
        check_range("CameraSettings", "baseline", self.baseline, 0.0, 10.0, low_open=True)   # 0: no stereo
        check_range("CameraSettings", "camera_height", self.camera_height, 0.0, 100.0, low_open=True)
        check_range("CameraSettings", "reduced", self.reduced, 1, min(self.width, self.height), integer=True)
        check_range("CameraSettings", "floor_tint", self.floor_tint, 0.0, 1.0)
        check_range("CameraSettings", "ceiling_tint", self.ceiling_tint, 0.0, 1.0)
        check_range("CameraSettings", "tilt", self.tilt, 0.0, math.radians(45))

    @property
    def focal_px(self) -> float:
        """Focal length in pixels: (width / 2) / tan(fov / 2)."""
        return self.width / 2 / math.tan(self.fov / 2)

    @property
    def horizon(self) -> float:
        """Image row of the horizon [px from the top, continuous]: height/2 - focal_px·tan(tilt)."""
        return self.height / 2 - self.focal_px * math.tan(self.tilt)


class RayHits(NamedTuple):
    """First wall hit along each ray."""

    distance: np.ndarray
    """Ray parameter t at the hit [m]: with direction vectors whose component along
    the heading is 1, it is the perpendicular (not fisheye) distance."""
    ix: np.ndarray
    """Column of the wall cell hit."""
    iy: np.ndarray
    """Row of the wall cell hit (from the south)."""
    side: np.ndarray
    """0 where the ray hit a face facing east/west (crossing x = const), 1 for north/south."""
    u: np.ndarray
    """Position of the hit along the wall face [m] (y on side 0, x on side 1)."""

    def __repr__(self):
        d = np.atleast_1d(self.distance)
        span = f", distance {d.min():.2f} .. {d.max():.2f} m" if d.size else ""
        return f"RayHits({d.size} rays{span})"


_VERTEX = 1e-9      # [cells] a crossing this close to a grid vertex checks the cells on both sides of it


def _first_wall(flat, cell, oa, ob, da, db, stride_a, stride_b, max_crossings, chunks=(12,)):
    """For every ray, the first crossing of a line a = k*cell with a wall cell behind it.

    "a" is the coordinate across the lines (x for the lines x = k*cell), "b" the one along them.
    Returns the ray parameter t of that crossing and the cell's indices across (a) and along (b)
    the lines (flat index a*stride_a + b*stride_b), searching a chunk of crossings at a time. Each
    crossing also checks the cell 1e-9 cells further along b, so a ray exactly through a grid
    vertex sees the cell diagonally ahead.
    """
    da = np.where(da == 0, 1e-12, da)            # parallel to the lines: the crossings are far away
    ahead = da > 0
    inv = 1.0 / da
    line0 = np.floor(oa / cell) + ahead          # the first line crossed
    # Its ray parameter, >= 0. For an origin on a line, floor(oa / cell) * cell - oa rounds to about
    # +-1e-16: the line is crossed at t = 0, not a little behind the origin (with an almost parallel
    # ray, da ~ 1e-16 at a heading of pi, that -1e-16 became -7 m and the cell fell off the grid).
    t0 = np.maximum((line0 * cell - oa) * inv, 0.0)
    t_step = cell * np.abs(inv)                  # ray parameter between two crossings
    a0 = (line0 - 1 + ahead).astype(np.intp)     # the cell behind the first line
    a_step = np.where(ahead, 1, -1)
    b0 = (ob + t0 * db) / cell                   # b of crossing j is b0 + b_step * j [cells]
    b_step = t_step * db / cell
    v_b = np.sign(b_step) * _VERTEX              # the way the ray moves along b, 1e-9 cells
    # Per ray, as columns: flat index of crossing j = i0 + di*j + floor(b0 + b_step*j)*stride_b.
    cols = [c[:, None] for c in (a0 * stride_a, a_step * stride_a, b0, b_step, stride_b, v_b)]
    hit_j = np.full(da.shape, max_crossings - 1)
    todo = np.arange(da.size)                    # rays without a hit so far
    first = 0
    for size in list(chunks) + [max_crossings]:
        j = np.arange(first, min(first + size, max_crossings))
        i0, di, B0, DB, SB, VB = cols
        across, along = i0 + di * j, B0 + DB * j
        wall = np.take(flat, across + along.astype(np.intp) * SB, mode="clip")      # b >= 0 while on the grid
        wall |= np.take(flat, across + (along + VB).astype(np.intp) * SB, mode="clip")
        k = wall.argmax(axis=1)                                        # first wall in the chunk
        found = wall[np.arange(todo.size), k] != 0
        hit_j[todo[found]] = first + k[found]
        first += size
        if found.all() or first >= max_crossings:
            break
        todo = todo[~found]
        cols = [c[~found] for c in cols]
    a_hit, b_hit = a0 + a_step * hit_j, b0 + b_step * hit_j
    at = b_hit.astype(np.intp)
    wall_at = np.take(flat, a_hit * stride_a + at * stride_b, mode="clip") != 0
    return t0 + t_step * hit_j, a_hit, np.where(wall_at, at, (b_hit + v_b).astype(np.intp))


_STRIDES = {}


def _strides(w: int, n: int) -> tuple:
    """The flat-index strides across and along the lines of n x-line rays, then n y-line rays."""
    if (w, n) not in _STRIDES:
        _STRIDES[(w, n)] = (np.repeat([1, w], n), np.repeat([w, 1], n))
    return _STRIDES[(w, n)]


def _first_wall_of_one(flat: bytes, cell, oa, ob, da, db, stride_a, stride_b, max_crossings) -> tuple:
    """_first_wall for one ray in plain Python floats, the same operations in the same order, so the
    same hit to the bit: a few rays (the ground truth's three a decision) cost less so than numpy's set-up."""
    da = da if da != 0 else 1e-12
    ahead, inv, last = int(da > 0), 1.0 / da, len(flat) - 1
    line0 = math.floor(oa / cell) + ahead
    t0, t_step = max((line0 * cell - oa) * inv, 0.0), cell * abs(inv)
    a0, a_step, b0, b_step = line0 - 1 + ahead, 1 if ahead else -1, (ob + t0 * db) / cell, t_step * db / cell
    v_b = math.copysign(_VERTEX, b_step) if b_step else 0.0
    for j in range(max_crossings):                  # an index off the grid is clipped, as np.take's mode="clip"
        across, along = (a0 + a_step * j) * stride_a, b0 + b_step * j
        k, k2 = across + int(along) * stride_b, across + int(along + v_b) * stride_b
        if flat[k if 0 <= k <= last else (k > 0) * last] or flat[k2 if 0 <= k2 <= last else (k2 > 0) * last]:
            break
    a_hit, b_hit = a0 + a_step * j, b0 + b_step * j
    at, k = int(b_hit), a_hit * stride_a + int(b_hit) * stride_b
    return t0 + t_step * j, a_hit, at if flat[k if 0 <= k <= last else (k > 0) * last] else int(b_hit + v_b)


def cast_rays(grid: np.ndarray, cell: float, ox, oy, dx, dy) -> RayHits:
    """Cast rays from (ox, oy) [m] along (dx, dy) over an occupancy grid.

    Vectorised over rays: the crossings of every ray with the grid lines x = k*cell and
    y = k*cell are (rays x crossings) arrays; the first crossing with a wall cell behind it, in
    either family, is the hit (the map's outer ring is wall). Up to 8 rays on a grid of at most 256
    cells a side go one at a time in plain Python (_first_wall_of_one), to the same bits.
    """
    dx, dy = np.asarray(dx, float).ravel(), np.asarray(dy, float).ravel()
    n = dx.size
    if n <= 8 and max(grid.shape) <= 256:       # (a NaN, an infinity or an overflow goes the numpy way)
        (h, w), flat, hits, cell = grid.shape, np.asarray(grid, dtype=np.uint8).tobytes(), [], float(cell)
        try:
            for x0, y0, ddx, ddy in zip(*(v.ravel().tolist() for v in np.broadcast_arrays(ox, oy, dx, dy))):
                tx, ax, bx = _first_wall_of_one(flat, cell, x0, y0, ddx, ddy, 1, w, max(w, h) + 1)
                ty, ay, by = _first_wall_of_one(flat, cell, y0, x0, ddy, ddx, w, 1, max(w, h) + 1)
                hits.append((ty, by, ay, 1, x0 + ty * ddx) if ty < tx else (tx, ax, bx, 0, y0 + tx * ddy))
            return RayHits(*(np.array(c, dtype=t).reshape(n) for c, t in
                             zip(zip(*hits) if hits else [()] * 5, (float, np.intp, np.intp, np.int8, float))))
        except (ValueError, OverflowError):
            pass
    # Both families at once: first every ray against x-lines, then against y-lines;
    # "a" is the coordinate across the lines, "b" the one along them.
    o = np.empty((2, 2, n))                       # [family][a, b]
    o[0, 0], o[0, 1], o[1, 0], o[1, 1] = ox, oy, oy, ox
    d = np.empty((2, 2, n))
    d[0, 0], d[0, 1], d[1, 0], d[1, 1] = dx, dy, dy, dx
    h, w = grid.shape
    flat = grid.ravel() if grid.dtype == np.uint8 and grid.flags.c_contiguous else \
        np.ascontiguousarray(grid, dtype=np.uint8).ravel()
    t, a, b = _first_wall(flat, cell, o[:, 0].ravel(), o[:, 1].ravel(), d[:, 0].ravel(), d[:, 1].ravel(),
                          *_strides(w, n), max(w, h) + 1)
    ox, oy = o[0, 0], o[0, 1]
    side = (t[n:] < t[:n]).astype(np.int8)        # 1: the y-line crossing came first
    on_y = side == 1
    dist = np.where(on_y, t[n:], t[:n])
    ix = np.where(on_y, b[n:], a[:n])
    iy = np.where(on_y, a[n:], b[:n])
    u = np.where(on_y, ox + dist * dx, oy + dist * dy)
    return RayHits(dist, ix, iy, side, u)


class StereoView(NamedTuple):
    """What the two cameras saw."""

    left: np.ndarray
    """Left camera image, (height, width, 3) uint8."""
    right: np.ndarray
    """Right camera image, (height, width, 3) uint8."""
    depth_left: np.ndarray
    """Perpendicular distance to the wall in every column of the left image [m]."""
    depth_right: np.ndarray
    """Perpendicular distance to the wall in every column of the right image [m]."""

    def __repr__(self):
        h, w, _ = self.left.shape
        return (f"StereoView(left and right {w}x{h} RGB, depth {self.depth_left.min():.2f} to "
                f"{self.depth_left.max():.2f} m)")


TEXTURE_SIZE = (32, 128)   #: Texels (rows, columns) of a wall texture; it spans one tile along a wall


def wall_texture(palette: str, side: int = 0) -> np.ndarray:
    """The texture of a palette's walls, (32, 128, 3) uint8; side 1 is shaded darker.

    Irregular vertical stripes and fine noise give stereo matching something
    to match; a band near the floor gives the walls a skirting.
    """
    base, stripe, band = (np.array(c, float) for c in PALETTES[palette])
    th, tw = TEXTURE_SIZE
    rng = np.random.default_rng(list(PALETTES).index(palette) + 1)  # the same texture every run
    img = np.empty((th, tw, 3))
    img[:] = base
    col = 0
    while col < tw:
        gap, width = rng.integers(3, 14), rng.integers(2, 7)
        img[:, col + gap:col + gap + width] = stripe if rng.random() < 0.6 else band
        col += gap + width
    img[: th // 6] = band * 0.8                    # skirting (row 0 is the floor end)
    img += rng.normal(0, 12, size=(th, tw, 1))
    if side:
        img *= 0.78
    return np.clip(img, 0, 255).astype(np.uint8)


def split_rgb(image: np.ndarray) -> tuple:
    """RGB splitting: one (H, W) plane per colour component, values 0..255."""
    return image[..., 0], image[..., 1], image[..., 2]


def grey_levels(images) -> np.ndarray:
    """Luma 0.299 R + 0.587 G + 0.114 B of (..., 3) images, rounded to uint8."""
    luma = images.astype(np.float32) @ np.array([0.299, 0.587, 0.114], np.float32)
    return np.clip(luma + 0.5, 0, 255).astype(np.uint8)



class StereoCameras:
    """Two parallel cameras baseline/2 to the left and right of the robot's centre, looking along the
    heading, and their renderer: ``render(pose)`` gives a StereoView (both images, column depths)."""

    def __init__(self, map: Map, settings: CameraSettings | None = None):
        self.map = map
        self.settings = s = settings or CameraSettings()
        th, tw = TEXTURE_SIZE
        # One colour table: all wall textures (palette x side), then, for every palette, the
        # floor or ceiling colour of every image row; each pixel is an index into it.
        textures = np.stack([np.stack([wall_texture(p, side) for side in (0, 1)]) for p in map.palettes])
        slope = (s.horizon - (np.arange(s.height) + 0.5)) / s.focal_px      # up-slope of each row
        below = slope < 0                           # below the horizon: floor, above: ceiling
        self._sky_dist = np.where(below, s.camera_height, map.settings.wall_height - s.camera_height) \
            / np.maximum(np.abs(slope), 1e-9)                              # [m] along the heading
        shade = np.clip(1.2 / (1.0 + 0.35 * self._sky_dist), 0.25, 1.0)[:, None]
        sky = []
        for p in map.palettes:
            base, _, band = (np.array(c, float) for c in PALETTES[p])
            floor = s.floor_tint * base + (1 - s.floor_tint) * np.array([92, 84, 76.0])
            ceiling = s.ceiling_tint * band + (1 - s.ceiling_tint) * np.array([200, 205, 215.0])
            sky.append(np.where(below[:, None], floor, ceiling) * shade)
        colours = np.concatenate([textures.reshape(-1, 3), np.clip(np.concatenate(sky), 0, 255).astype(np.uint8)])
        self.colour_table = colours.view(np.dtype((np.void, 3))).ravel()        # take() copies 3 bytes a pixel
        """Every colour a pixel can take, 3 bytes each: the wall textures, then each palette's floor and
        ceiling rows; an image is one np.take of it by the pixels' indices."""
        self._rows = np.arange(s.height, dtype=np.intp)[:, None]
        n = map.settings.cells_per_tile
        tile_palette = map.palette_index[n // 2::n, n // 2::n].ravel()      # [ty * cols + tx]
        self._tile_sky = (textures.shape[0] * 2 * th * tw + tile_palette * s.height).astype(np.intp)
        self._sky_dist = self._sky_dist.astype(np.float32)[:, None]
        self._slope = slope.astype(np.float32)[:, None]
        self._texel_per_m = np.float32(th / map.settings.wall_height)
        cx = ((np.arange(s.width) + 0.5) / s.width * 2 - 1) * math.tan(s.fov / 2)
        self._cx = np.concatenate([cx, cx])                                 # both cameras at once
        self._side = np.repeat([-s.baseline / 2, s.baseline / 2], s.width)  # left camera, then right
        self._buffers = (np.empty((2, s.height, s.width), np.float32), np.empty((2, s.height, s.width), np.int32))
        self._sky_buffers = (np.empty((2, s.height, s.width), np.float32), np.empty((2, s.height, s.width), np.intp),
                             np.empty((2, s.height, s.width), np.intp))
        self._filters = {}                          # (h, w, size) -> reduce's two matrices

    def rays(self, pose):
        """Origins and directions of the 2 x width rays (left camera first)."""
        x, y, th = pose
        fx, fy = math.cos(th), math.sin(th)
        rx, ry = fy, -fx                                      # unit vector to the robot's right
        return x + self._side * rx, y + self._side * ry, fx + self._cx * rx, fy + self._cx * ry

    def render(self, pose) -> StereoView:
        """Render both cameras at ``pose`` (x, y, theta): per column the wall hit, its distance z and
        texture column (columns); per pixel the texture row v = floor((camera_height + slope(row) · z)
        · texels per metre) on the wall, else the floor or ceiling seen there (compose)."""
        rays = self.rays(pose)
        return self.compose(*self.columns(*rays), *rays)

    def columns(self, ox, oy, dx, dy) -> tuple:
        """The per-column work of rendering, for rays (origins ox, oy and directions dx, dy, of any
        number of poses): (z, base), the distance [m] to the wall each ray hits and the colour-table
        index of that wall's texture column (int32)."""
        m, (th, tw) = self.map, TEXTURE_SIZE
        hit = cast_rays(m.grid, m.settings.cell_size, ox, oy, dx, dy)
        pal = m.palette_index[hit.iy, hit.ix]
        u = ((hit.u % m.settings.tile_size) * (tw / m.settings.tile_size)).astype(np.intp) % tw
        return hit.distance, ((pal * 2 + hit.side) * (th * tw) + u).astype(np.int32)

    def compose(self, z, base, ox, oy, dx, dy) -> StereoView:
        """One pose's two images from its columns (columns(): depth z and texture column base, both
        (2 x width,)) and its rays (rays())."""
        s, th, tw = self.settings, *TEXTURE_SIZE
        w, shape = s.width, (2, 1, s.width)
        height, idx = self._buffers
        # Texture row of every pixel (row 0 is the floor end); the +th keeps the truncation
        # towards zero from folding small negatives onto row 0.
        np.multiply(self._slope, z.astype(np.float32).reshape(shape), out=height)
        height += s.camera_height
        height *= self._texel_per_m
        height += th
        v = height.astype(np.int32)                  # a colour table far below 2^31 entries
        v -= th                                                               # (camera, row, column)
        wall = v.view(np.uint32) < th
        v *= tw
        v += base.reshape(shape)
        np.copyto(idx, self._sky(ox, oy, dx, dy))
        np.copyto(idx, v, where=wall)
        img = np.take(self.colour_table, idx).view(np.uint8).reshape(2, s.height, w, 3)
        return StereoView(img[0], img[1], z[:w], z[w:])

    def _sky(self, ox, oy, dx, dy) -> np.ndarray:
        """The floor or ceiling colour index of every pixel, (2, height, width): the tile under the
        point seen, and its palette. (Points beyond a wall are hidden by it, so off-map garbage
        there never shows.)"""
        m, shape = self.map, (2, 1, self.settings.width)
        ts = m.settings.tile_size
        t, tile, row = self._sky_buffers
        np.multiply(self._sky_dist, (dy / ts).astype(np.float32).reshape(shape), out=t)
        t += (oy / ts).astype(np.float32).reshape(shape)                   # tile units north
        np.copyto(tile, t, casting="unsafe")                                # truncated, as astype does
        tile *= m.cols
        np.multiply(self._sky_dist, (dx / ts).astype(np.float32).reshape(shape), out=t)
        t += (ox / ts).astype(np.float32).reshape(shape)                   # tile units east
        np.copyto(row, t, casting="unsafe")
        tile += row
        np.take(self._tile_sky, tile, mode="clip", out=row)
        row += self._rows
        return row

    def reduce(self, image: np.ndarray, size: int | None = None) -> np.ndarray:
        """Reduce camera images (..., H, W, 3) uint8 to (..., size, size, 3), size 1 to min(H, W) (None:
        settings.reduced), by Pillow's bilinear filter (a triangle as wide as two patches: each output
        pixel averages its whole patch, the paper's "integrated scaling") as Wy · image · Wxᵀ, rounded
        once: within a grey level of Pillow's resize, which rounds after each pass."""
        image, size = np.asarray(image), self.settings.reduced if size is None else size
        if image.dtype != np.uint8 or image.ndim < 3 or image.shape[-1] != 3:
            raise NavmemError(f"StereoCameras.reduce expects (H, W, 3) uint8 RGB images (or a batch of them, "
                              f"(..., H, W, 3)), not {image.dtype} of shape {image.shape}; convert with "
                              "np.clip(image, 0, 255).astype(np.uint8)")
        *batch, h, w, _ = image.shape
        check_range("StereoCameras.reduce", "size", size, 1, min(h, w), integer=True)
        if (h, w, size) not in self._filters:      # W[o, x] = 1 - |x - o's centre| / factor, rows summing to 1
            tent = lambda n: np.maximum(0, 1 - np.abs((np.arange(n) + 0.5) * size / n - np.arange(size)[:, None] - 0.5))
            self._filters[h, w, size] = [(t / t.sum(1, keepdims=True)).astype(np.float32) for t in (tent(h), tent(w))]
        wy, wx = self._filters[h, w, size]
        flat, out = image.reshape(-1, h, w * 3), np.empty((int(np.prod(batch, dtype=int)), size, size, 3), np.uint8)
        for k in range(0, len(flat), 8):           # 8 images at a time: their floats stay in the cache
            rows = np.matmul(wy, flat[k:k + 8].astype(np.float32)).reshape(-1, w, 3).transpose(0, 2, 1)
            out[k:k + 8] = (np.matmul(rows, wx.T).transpose(0, 2, 1) + 0.5).reshape(-1, size, size, 3)
        return out.reshape(*batch, size, size, 3)

    def __repr__(self):
        s = self.settings
        return (f"StereoCameras({s.width}x{s.height} px, fov {math.degrees(s.fov):g} deg, "
                f"baseline {s.baseline:g} m, on map {self.map.name!r})")


# =============================================================================
# 4. Processing Image Module
# =============================================================================
# The paper's Processing Image Module (its section 2.1) turns a stereo pair into
# two classes: the Region Classifier (Figure 2.1, three layers of LVQ2 networks
# on the 10x10 images) the class of region; the View Classifier (Figure 2.2, a
# stereo distance profile clustered by a Kohonen VQ) the class of view:
#
#   LVQ rules ......... in_window, lvq1_update, lvq2_update, linear_rate
#   LVQ networks ...... knn_correct, init_class_balanced, train_codebooks, LVQNetwork,
#                       fit_lvq_networks
#   Kohonen VQ ........ vq_update, KohonenVQ
#   Region Classifier . RegionSettings, RegionClassifier
#   View Classifier ... ViewSettings, column_disparities, depth_from_disparity,
#                       distance_profiles, true_profiles, ViewClassifier
#   The module ........ ProcessingImageModule
#   (the labelled views it learns from, train_pim and its file are the lab's)
#
# Conventions: a codebook m is (K, D), one prototype per row, with classes
# labels (K,); a sample x is (D,) with class y; d_k = ||x - m_k|| (plain, not
# squared). The rules return a new codebook and never change their inputs.
# Ties between equally near prototypes go to the lower index.


# -- LVQ rules: one sample, one step -------------------------------------------


def two_nearest(m, x) -> tuple:
    """Indices of the nearest and next-nearest PROTOTYPES (whatever their class), and all distances."""
    d = np.sqrt(((np.asarray(m, float) - x) ** 2).sum(axis=1))
    i, j = np.argsort(d, kind="stable")[:2]
    return int(i), int(j), d


def in_window(d_i: float, d_j: float, w: float) -> bool:
    """Does x fall in the window between its two nearest prototypes? min(d_i/d_j, d_j/d_i) > s with
    s = (1 - w)/(1 + w), w the relative window width (0.2 to 0.3), on plain distances as Kohonen
    (1990). x on one prototype (ratio 0) is not in the window; on both (0/0) it is."""
    small, large = min(d_i, d_j), max(d_i, d_j)
    return large == 0 or small / large > (1 - w) / (1 + w)


def lvq1_update(m, labels, x, y, alpha: float) -> np.ndarray:
    """LVQ1: m_c <- m_c + s·α·(x - m_c), c the nearest prototype, s = +1 if its class is y, else -1."""
    m = np.array(m, dtype=float)
    c = int(np.argmin(((m - x) ** 2).sum(axis=1)))
    s = 1.0 if labels[c] == y else -1.0
    m[c] += s * alpha * (x - m[c])
    return m


def lvq2_update(m, labels, x, y, alpha: float, window: float = 0.3) -> np.ndarray:
    """LVQ2 (Kohonen's original): only when the nearest prototype i is wrong, the next-nearest
    j is right and x is in their window; then

        m_i <- m_i - α·(x - m_i),   m_j <- m_j + α·(x - m_j).

    In every other case nothing moves (no fall-back to LVQ1).
    """
    m = np.array(m, dtype=float)
    i, j, d = two_nearest(m, x)
    if labels[i] != y and labels[j] == y and in_window(d[i], d[j], window):
        m[i] -= alpha * (x - m[i])
        m[j] += alpha * (x - m[j])
    return m


def linear_rate(alpha0: float, t: int, T: int) -> float:
    """Linear decay α(t) = α0·(T - t)/T: α0 at step 0, zero at step T (LVQ_PAK's usual)."""
    return alpha0 * (T - t) / T


register_variant("learning_rate", "linear", linear_rate)


# -- LVQ networks: initialisation, the rules vectorised, a codebook on a grid --


def _squared_distances(X, m) -> np.ndarray:
    """||x_n - m_k||² for every sample and prototype, (N, K): one matrix product, clipped at 0."""
    d2 = (X * X).sum(axis=1)[:, None] - 2.0 * (X @ m.T) + (m * m).sum(axis=1)[None, :]
    return np.maximum(d2, 0.0)


def fit_scaling(X) -> tuple:
    """Per-input mean and standard deviation, to z-score inputs: z = (x - mean) / scale (a constant
    input gets scale 1)."""
    X = np.asarray(X, float)
    mean, scale = X.mean(axis=0), X.std(axis=0)
    scale[scale == 0] = 1.0
    return mean, scale


def knn_correct(X, y, k: int = 5) -> np.ndarray:
    """Does a leave-one-out vote of the k nearest samples give each sample its own class? (N,) bool.
    A tie for the most votes counts as not correct; among samples equally near, the lower index wins."""
    X, y = np.asarray(X, float), np.asarray(y)
    classes, yi = np.unique(y, return_inverse=True)
    k = min(k, len(X) - 1)
    one_hot = (yi[:, None] == np.arange(len(classes))).astype(np.float32)
    out = np.empty(len(X), dtype=bool)
    for start in range(0, len(X), 512):                 # 512 rows of distances at a time
        rows = np.arange(start, min(start + 512, len(X)))
        d2 = _squared_distances(X[rows], X)
        d2[np.arange(len(rows)), rows] = np.inf
        # The k nearest, as the first k of a stable sort, without sorting: all strictly
        # nearer than the k-th distance, then the lowest-indexed ones tied with it.
        kth = np.partition(d2, k - 1, axis=1)[:, k - 1:k]
        nearer, tied = d2 < kth, d2 == kth
        chosen = nearer | (tied & (np.cumsum(tied, axis=1) <= k - nearer.sum(axis=1, keepdims=True)))
        votes = (chosen.astype(np.float32) @ one_hot).astype(np.int64)      # neighbours in each class
        own = votes[np.arange(len(rows)), yi[rows]]
        votes[np.arange(len(rows)), yi[rows]] = -1
        out[rows] = own > votes.max(axis=1)
    return out


def init_class_balanced(X, y, per_class: int, rng: np.random.Generator, k: int = 5) -> tuple:
    """Initial codebook: ``per_class`` training samples of every class (sorted class order), drawn
    among those a k-NN vote classifies correctly (topped up from the others if too few).
    Returns (codebook (C·per_class, D), labels), grouped by class."""
    check_rng(rng)
    X, y = np.asarray(X, float), np.asarray(y)
    good = knn_correct(X, y, k)
    picked = []
    for c in np.unique(y):
        members = np.flatnonzero(y == c)
        if len(members) < per_class:
            raise NavmemError(f"class {c} has {len(members)} training samples, fewer than the "
                              f"{per_class} prototypes per class asked for")
        ok, other = members[good[members]], members[~good[members]]
        if len(ok) >= per_class:
            picked.append(rng.choice(ok, per_class, replace=False))
        else:
            picked.append(np.concatenate([ok, rng.choice(other, per_class - len(ok), replace=False)]))
    idx = np.concatenate(picked)
    return X[idx].copy(), y[idx].copy()


def _lvq1_steps(m, labels, diff, d2, y, alpha: float, state: dict) -> None:
    """lvq1_update on B codebooks at once, in place: diff (B, K, D) is x - m, d2 (B, K) its squared length."""
    b = state["b"]
    c = np.argmin(d2, axis=1)
    s = np.where(labels[b, c] == y, 1.0, -1.0)
    m[b, c] += (s * alpha)[:, None] * diff[b, c]


def _lvq2_steps(m, labels, diff, d2, y, alpha: float, state: dict) -> None:
    """lvq2_update on B codebooks at once, in place (the window is state["window"])."""
    b, w = state["b"], state["window"]
    i, j = np.argsort(d2, axis=1, kind="stable")[:, :2].T
    di, dj = np.sqrt(d2[b, i]), np.sqrt(d2[b, j])
    near, far = np.minimum(di, dj), np.maximum(di, dj)
    inside = (far == 0) | (near > (1 - w) / (1 + w) * far)
    go = b[(labels[b, i] != y) & (labels[b, j] == y) & inside]
    m[go, i[go]] -= alpha * diff[go, i[go]]
    m[go, j[go]] += alpha * diff[go, j[go]]


register_variant("codebook_rule", "lvq1", _lvq1_steps)
register_variant("codebook_rule", "lvq2", _lvq2_steps)


def train_codebooks(Z, y, m, labels, rule: str, epochs: float, alpha0: float, rng: np.random.Generator,
                    window: float = 0.3, schedule: str = "linear") -> np.ndarray:
    """Train B codebooks at once, in place, by a codebook rule of VARIANTS.

    Z (B, N, D): network b sees Z[b]; y (N,) the classes, shared; m (B, K, D) and labels (B, K).
    Every epoch visits the samples in one random order, shared by the B networks, for
    round(epochs·N) steps in all, at the rate α(t) of ``schedule``: step for step the arithmetic
    of lvq1_update and lvq2_update."""
    step = variant("codebook_rule", rule, "train_codebooks.rule")
    rate = variant("learning_rate", schedule, "train_codebooks.schedule")
    B, N, _ = Z.shape
    state = {"b": np.arange(B), "window": window, "alpha0": float(alpha0)}   # a rule may keep more in it
    T, t = int(round(epochs * N)), 0
    while t < T:
        for n in rng.permutation(N)[:T - t]:
            diff = Z[:, n, None, :] - m                               # (B, K, D): x - m_k
            step(m, labels, diff, np.einsum("bkd,bkd->bk", diff, diff), y[n], rate(alpha0, t, T), state)
            t += 1
    return m


class LVQNetwork:
    """A supervised LVQ codebook laid out on a (rows, cols) grid: one row per class.

    Prototype k sits at grid node (k // cols, k % cols), so "the coordinates of its winner node"
    (the paper's output of a network) are two numbers, the row naming the class; no neighbourhood
    between nodes. Inputs are z-scored with the training data's mean and scale; the codebook lives
    in that scaled space. Train with ``LVQNetwork.fit`` or, several at once, ``fit_lvq_networks``.
    """

    def __init__(self, codebook, labels, mean, scale, cols: int):
        self.codebook = np.asarray(codebook, float)
        """(K, D) prototypes, in the scaled space."""
        self.labels = np.asarray(labels, np.int64)
        """(K,) class of every prototype."""
        self.mean, self.scale = np.asarray(mean, float), np.asarray(scale, float)
        self.cols = int(cols)
        """Prototypes per class: the grid's width."""

    @property
    def grid(self) -> tuple:
        """(rows, cols) of the grid."""
        return len(self.codebook) // self.cols, self.cols

    @classmethod
    def fit(cls, X, y, per_class: int, rng: np.random.Generator, settings: RegionSettings | None = None):
        """Train one network on X (N, D) with integer classes y (N,)."""
        return fit_lvq_networks([X], y, per_class, rng, settings)[0]

    def distances(self, X) -> np.ndarray:
        """Distances [scaled units] from every row of X to every prototype, (N, K)."""
        X = np.atleast_2d(np.asarray(X, float))
        if X.shape[1] != self.codebook.shape[1]:
            raise NavmemError(f"this LVQNetwork takes {self.codebook.shape[1]} inputs, not {X.shape[1]}")
        return np.sqrt(_squared_distances((X - self.mean) / self.scale, self.codebook))

    def winner(self, X) -> np.ndarray:
        """Index of the nearest prototype of every row of X, (N,)."""
        return np.argmin(self.distances(X), axis=1)

    def winner_coords(self, X) -> np.ndarray:
        """Grid coordinates (row, col) of every row's winner node, (N, 2) float."""
        k = self.winner(X)
        return np.stack([k // self.cols, k % self.cols], axis=1).astype(float)

    def class_distances(self, X) -> np.ndarray:
        """Distance from every row of X to the nearest prototype of each class, (N, rows)."""
        return self.distances(X).reshape(-1, *self.grid).min(axis=2)

    def predict(self, X) -> np.ndarray:
        """Class of every row of X: its winner's label, (N,)."""
        return self.labels[self.winner(X)]

    def __repr__(self):
        rows, cols = self.grid
        return (f"LVQNetwork({rows}x{cols} grid: {len(self.codebook)} prototypes of "
                f"{self.codebook.shape[1]} inputs, {len(np.unique(self.labels))} classes)")


def fit_lvq_networks(Xs, y, per_class: int, rng: np.random.Generator,
                     settings: RegionSettings | None = None) -> list:
    """Train one LVQNetwork per input array of Xs (each (N, D), same D) on the same classes y: a
    class-balanced initialisation from k-NN-correct samples, placement by ``settings.placement``
    (LVQ1 by default), then a short LVQ2 fine-tune (long LVQ2 runs drift), all in one vectorised loop."""
    s = settings or RegionSettings()
    check_rng(rng)
    y = np.asarray(y)
    if not np.issubdtype(y.dtype, np.integer):
        raise NavmemError(f"classes y must be integers, not {y.dtype}")
    Z, m, labels, scaling = [], [], [], []
    for X in Xs:
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[0] != len(y) or not np.isfinite(X).all():
            raise NavmemError(f"LVQ training needs finite inputs of shape (N, D) with N = {len(y)} "
                              f"classes given, not {X.shape}")
        mean, scale = fit_scaling(X)
        Z.append((X - mean) / scale)
        m0, l0 = init_class_balanced(Z[-1], y, per_class, rng, s.knn_k)
        m.append(m0)
        labels.append(l0)
        scaling.append((mean, scale))
    Z, m, labels = np.stack(Z), np.stack(m), np.stack(labels)
    train_codebooks(Z, y, m, labels, s.placement, s.placement_epochs, s.placement_alpha, rng)
    train_codebooks(Z, y, m, labels, "lvq2", s.lvq2_epochs, s.lvq2_alpha, rng, window=s.window)
    reach = 10 * np.abs(Z).max()
    if not np.isfinite(m).all() or np.abs(m).max() > reach:
        raise NavmemError(f"LVQ training diverged: the codebook reaches {np.abs(m).max():.3g}, the data only "
                          f"{reach / 10:.3g}; use placement 'lvq1' or a smaller placement_alpha")
    return [LVQNetwork(m[k], labels[k], *scaling[k], per_class) for k in range(len(Xs))]




# -- Kohonen VQ: unsupervised classes ------------------------------------------


def vq_update(m, counts, x) -> tuple:
    """One step of Kohonen VQ at α = 1/n_c (sequential k-means); returns (codebook, counts).

    c = argmin_k ||x - m_k||;  n_c <- n_c + 1;  m_c <- m_c + (x - m_c)/n_c.
    """
    m, counts = np.array(m, dtype=float), np.array(counts, dtype=np.int64)
    c = int(np.argmin(((m - x) ** 2).sum(axis=1)))
    counts[c] += 1
    m[c] += (x - m[c]) / counts[c]
    return m, counts


class KohonenVQ:
    """Unsupervised vector quantiser: the class of an input is the index of its nearest unit. Units
    start on distinct data samples; each epoch restarts the win counts at 1, so an epoch is one
    online k-means step. Inputs are z-scored as in LVQNetwork."""

    def __init__(self, codebook, mean, scale, counts=None):
        self.codebook = np.asarray(codebook, float)
        """(K, D) units, in the scaled space."""
        self.mean, self.scale = np.asarray(mean, float), np.asarray(scale, float)
        self.counts = np.zeros(len(self.codebook), np.int64) if counts is None else np.asarray(counts, np.int64)
        """(K,) wins of every unit in the last training epoch."""

    @classmethod
    def fit(cls, X, n_classes: int, rng: np.random.Generator, epochs: int = 5) -> KohonenVQ:
        """Quantise X (N, D) into n_classes units by ``epochs`` shuffled passes of vq_update."""
        check_rng(rng)
        X = np.asarray(X, float)
        mean, scale = fit_scaling(X)
        Z = (X - mean) / scale
        distinct = np.unique(Z, axis=0)
        if len(distinct) < n_classes:
            raise NavmemError(f"{len(distinct)} distinct inputs cannot make {n_classes} classes")
        m = distinct[rng.choice(len(distinct), n_classes, replace=False)]
        for _ in range(epochs):
            counts = np.ones(n_classes, np.int64)
            for n in rng.permutation(len(Z)):
                m, counts = vq_update(m, counts, Z[n])
        return cls(m, mean, scale, counts - 1)

    def predict(self, X) -> np.ndarray:
        """Class (unit index) of every row of X, (N,)."""
        Z = (np.atleast_2d(np.asarray(X, float)) - self.mean) / self.scale
        return np.argmin(_squared_distances(Z, self.codebook), axis=1)

    def __repr__(self):
        return f"KohonenVQ({len(self.codebook)} units of {self.codebook.shape[1]} inputs, wins {self.counts.tolist()})"


# -- Region Classifier (Figure 2.1) --------------------------------------------
# Layer 1: six LVQ2 networks, one per camera and colour plane (10x10 = 100
# inputs each), on grids (regions x layer1_per_class). Layer 2: one LVQ2
# network over what layer 1 outputs. Layer 3: one LVQ2 network over the grid
# coordinates of layer 2's winner, giving the class of region.
#
# What layer 2 reads (RegionSettings.layer2_input): "coords", the paper's (row, col)
# of the six winners, 12 numbers; or "class_distances", for every network and
# region the distance to the region's nearest prototype, which holds the winner
# and how sure each network is of every other region (docs/guide/pim.rst).

LAYER2_INPUTS = ("class_distances", "coords")   #: What RegionSettings.layer2_input may feed layer 2.


@dataclass(frozen=True)
class RegionSettings:
    """Sizes and rates of the three-layer Region Classifier (and of every LVQNetwork)."""

    layer1_per_class: int | None = None
    """Prototypes per class of region in every layer-1 network, 1 to 1000; None: 224 in all, at
    least 8 a class, and no more than the fewest training views of a class."""
    layer2_per_class: int = 8
    """Prototypes per class of region in the layer-2 network (layer 3 has one per layer-2 node);
    no more than the fewest training views of a class (a tiny training set)."""
    layer2_input: str = "class_distances"
    """What layer 2 reads: 'class_distances' or the paper's 'coords' (see above)."""
    placement: str = "lvq1"
    """Rule that places a codebook before LVQ2: a codebook rule of VARIANTS other than 'lvq2'."""
    placement_epochs: float = 10.0
    """Passes of the placement rule over the training views."""
    placement_alpha: float = 0.02
    """Its start rate on z-scored inputs (OLVQ1: also the cap), in [0, 1); a larger one drifts far."""
    lvq2_epochs: float = 1.0
    """Passes of the LVQ2 fine-tune: short, for long LVQ2 runs drift (Kohonen)."""
    lvq2_alpha: float = 0.03
    """LVQ2 start rate, falling linearly to 0."""
    window: float = 0.3
    """Relative window width w of LVQ2 (plain distances)."""
    knn_k: int = 5
    """Neighbours in the k-NN vote that picks the initial prototypes."""

    def __post_init__(self):
        if self.layer1_per_class is not None:
            check_range("RegionSettings", "layer1_per_class", self.layer1_per_class, 1, 1000, integer=True)
        check_range("RegionSettings", "layer2_per_class", self.layer2_per_class, 1, 1000, integer=True)
        check_choice("RegionSettings", "layer2_input", self.layer2_input, LAYER2_INPUTS)
        variant("codebook_rule", self.placement, "RegionSettings.placement", but=("lvq2",))
        check_range("RegionSettings", "placement_epochs", self.placement_epochs, 0.0, 1000.0)
        check_range("RegionSettings", "placement_alpha", self.placement_alpha, 0.0, 1.0, high_open=True)
        check_range("RegionSettings", "lvq2_epochs", self.lvq2_epochs, 0.0, 1000.0)
        check_range("RegionSettings", "lvq2_alpha", self.lvq2_alpha, 0.0, 1.0, high_open=True)
        check_range("RegionSettings", "window", self.window, 0.0, 1.0, high_open=True)
        check_range("RegionSettings", "knn_k", self.knn_k, 1, 100, integer=True)


PLANE_NAMES = tuple(f"{c} {p}" for c in ("left", "right") for p in ("red", "green", "blue"))  #: Both cameras' RGB.


def image_planes(images) -> list:
    """RGB splitting of reduced stereo views (N, 2, 10, 10, 3): six (N, 100) arrays, in PLANE_NAMES order."""
    images = np.asarray(images)
    if images.ndim != 5 or images.shape[1] != 2 or images.shape[-1] != 3:
        raise NavmemError(f"expected reduced stereo views of shape (N, 2, H, W, 3), not {images.shape}")
    return [images[:, cam, :, :, ch].reshape(len(images), -1).astype(float) for cam in (0, 1) for ch in (0, 1, 2)]


def _layer1_output(layer1: list, planes: list, layer2_input: str) -> np.ndarray:
    """What layer 2 reads, (N, F): winners' coordinates or class distances of the six networks."""
    if layer2_input == "coords":
        return np.concatenate([net.winner_coords(X) for net, X in zip(layer1, planes)], axis=1)
    return np.concatenate([net.class_distances(X) for net, X in zip(layer1, planes)], axis=1)


class RegionClassifier:
    """Class of region from a reduced stereo pair: three layers of LVQ2 networks (Figure 2.1).

    >>> rc = RegionClassifier.fit(train.images, train.region, np.random.default_rng(0))
    >>> rc.predict(test.images)                 # region indices (N,)
    """

    def __init__(self, layer1: list, layer2: LVQNetwork, layer3: LVQNetwork, settings: RegionSettings):
        self.layer1, self.layer2, self.layer3, self.settings = layer1, layer2, layer3, settings

    @classmethod
    def fit(cls, images, region, rng: np.random.Generator, settings: RegionSettings | None = None,
            progress=None) -> RegionClassifier:
        """Train the layers one after the other on the same views; ``progress(message)`` after each."""
        s = settings or RegionSettings()
        region = np.asarray(region, np.int64)
        planes = image_planes(images)
        counts = np.bincount(region)
        per_class = s.layer1_per_class or min(max(8, 224 // len(counts)), int(counts[counts > 0].min()))
        layer1 = fit_lvq_networks(planes, region, per_class, rng, s)
        if progress:
            progress("region classifier: layer 1 (six networks) trained")
        out1 = _layer1_output(layer1, planes, s.layer2_input)
        layer2 = LVQNetwork.fit(out1, region, min(s.layer2_per_class, int(counts[counts > 0].min())), rng, s)
        if progress:
            progress("region classifier: layer 2 trained")
        # Layer 3 reads the grid coordinates of layer 2's winner: one prototype on every layer-2
        # node, labelled with the class most of the views that node wins belong to. Every input
        # lies ON a prototype, so the LVQ2 run that follows moves nothing: a relabelling.
        won = layer2.winner(out1)
        rows, cols = layer2.grid
        votes = np.zeros((rows * cols, region.max() + 1), np.int64)
        np.add.at(votes, (won, region), 1)
        labels = np.where(votes.sum(axis=1) > 0, votes.argmax(axis=1), layer2.labels)
        nodes = np.stack([np.arange(rows * cols) // cols, np.arange(rows * cols) % cols], axis=1).astype(float)
        coords = nodes[won]
        m = train_codebooks(coords[None], region, nodes[None].copy(), labels[None], "lvq2",
                            s.lvq2_epochs, s.lvq2_alpha, rng, window=s.window)
        layer3 = LVQNetwork(m[0], labels, np.zeros(2), np.ones(2), cols)
        if progress:
            progress("region classifier: layer 3 trained")
        return cls(layer1, layer2, layer3, s)

    def predict(self, images) -> np.ndarray:
        """Class of region (index into Map.regions) of every reduced view (N, 2, 10, 10, 3)."""
        out1 = _layer1_output(self.layer1, image_planes(images), self.settings.layer2_input)
        return self.layer3.predict(self.layer2.winner_coords(out1))

    def __repr__(self):
        s = self.settings
        return (f"RegionClassifier(layer 1: 6 x {self.layer1[0].grid}, layer 2 on {s.layer2_input!r}: "
                f"{self.layer2.grid}, layer 3: {len(self.layer3.codebook)} nodes)")


# -- View Classifier (Figure 2.2) ----------------------------------------------
# Walls are vertical, so every image column sees one wall at one depth: the
# matching cost of a disparity d is summed down the whole strip of rows (a
# tall, thin block), then averaged over `block` columns. One disparity per
# column, depth Z = f·B/d, and the profile is the median depth per column band.


@dataclass(frozen=True)
class ViewSettings:
    """Stereo matching and the Kohonen VQ of the View Classifier."""

    n_classes: int = 8
    """K, the number of classes of view (units of the Kohonen VQ)."""
    rows: tuple = (42, 58)
    """Image rows (start, stop) matched, around the horizon (row 50 of the level cameras): all wall for
    every wall nearer than 0.6 m (train_pim refuses rows that miss its cameras' horizon)."""
    max_disparity: int = 30
    """Largest disparity tried [px], 1 to 1000: walls nearer than focal_px·baseline/max_disparity [m] read wrong."""
    block: int = 7
    """Columns the matching cost is averaged over [px] (odd)."""
    n_bands: int = 8
    """Column bands of the distance profile (band 0 at the left)."""
    max_range: float = 10.0
    """Depths are clipped here [m]; no parallax at all reads as max_range too."""
    epochs: int = 5
    """Passes of the Kohonen VQ over the training profiles."""

    def __post_init__(self):
        check_range("ViewSettings", "n_classes", self.n_classes, 1, 1000, integer=True)
        if (not isinstance(self.rows, tuple) or len(self.rows) != 2
                or not all(isinstance(r, int) and not isinstance(r, bool) for r in self.rows)
                or not 0 <= self.rows[0] < self.rows[1] <= 4096):
            raise NavmemError(f"ViewSettings.rows = {self.rows!r} must be (start, stop) image rows, "
                              "whole numbers with 0 <= start < stop <= 4096")
        check_range("ViewSettings", "max_disparity", self.max_disparity, 1, 1000, integer=True)
        check_range("ViewSettings", "block", self.block, 1, 99, integer=True)
        if self.block % 2 == 0:
            raise NavmemError(f"ViewSettings.block = {self.block} must be odd, so that a window has a centre")
        check_range("ViewSettings", "n_bands", self.n_bands, 1, 1000, integer=True)
        check_range("ViewSettings", "max_range", self.max_range, 0.0, 1e6, low_open=True)
        check_range("ViewSettings", "epochs", self.epochs, 1, 1000, integer=True)


def _match_tables(D: int, w: int, r: int) -> tuple:
    """column_disparities' tables for D disparities over w columns and windows of 2r + 1, (D, w):
    where (d, x) has no partner (x < d), and how many columns its window averages (float32)."""
    x1, x2 = np.clip(np.arange(w) - r, 0, w), np.clip(np.arange(w) + r + 1, 0, w)
    lo = np.maximum(x1[None, :], np.arange(D)[:, None])                      # first column with a partner
    return np.arange(w)[None, :] < np.arange(D)[:, None], np.maximum(x2 - lo, 1).astype(np.float32)


def _batched(f, strips, size: int = 128) -> np.ndarray:
    """f over batches of ``size`` strips (their planes stay in the cache), joined."""
    if len(strips) <= size:
        return f(strips)
    return np.concatenate([f(strips[i:i + size]) for i in range(0, len(strips), size)])


def _disparities(strips, D: int, r: int, subpixel: bool, x0: int = 0, at_once: bool | None = None) -> np.ndarray:
    """column_disparities of columns x0 .. W-1 only (the others' sums are not made), (n, W - x0)."""
    n, _, rows, w = strips.shape
    at_once = n < 16 if at_once is None else at_once
    start, width = max(x0 - r, 0), w - x0
    # Columns first, the strips last (every slice below is one contiguous block). The column sums
    # Σ_rows |L[x'] - R[x' - d]| sit at x' = x0 - r + i, zero where x' has no partner or lies off
    # the strip, so that a window's sum is a sum of 2r + 1 shifted copies.
    grey = strips.dtype == np.uint8
    sums = np.zeros((D, width + 2 * r, n), (np.uint16 if rows <= 257 else np.uint32) if grey else np.float32)
    if at_once:                                      # a few strips: every disparity at once (fewer calls)
        kind = (np.int16 if rows <= 128 else np.int32) if grey else np.float32
        L, R = strips[:, 0, :, start:].astype(kind), strips[:, 1].astype(kind)
        padded = np.concatenate([np.zeros((n, rows, D - 1), kind), R], axis=2)
        shifted = np.lib.stride_tricks.sliding_window_view(padded, w, axis=2)[:, :, ::-1, start:]  # R[x - d]
        diff = L[:, :, None, :] - shifted                                     # (n, rows, D, x)
        column = np.abs(diff, out=diff).sum(axis=1, dtype=sums.dtype)        # (n, D, x)
        column[:, _match_tables(D, w, r)[0][:, start:]] = 0                   # no partner
        sums[:, start - x0 + r:w - x0 + r] = column.transpose(1, 2, 0)
    else:                                            # many: a disparity at a time, over the batch
        L, R = (np.ascontiguousarray(strips[:, k].transpose(2, 1, 0), None if grey else np.float32) for k in (0, 1))
        high = np.empty((w, rows, n), L.dtype)
        for d in range(D):
            a = max(start, d)
            if a >= w:
                continue
            h = high[:w - a]
            if grey:                                 # |L - R| = max - min, in 8 bits
                np.maximum(L[a:], R[a - d:w - d], out=h)
                h -= np.minimum(L[a:], R[a - d:w - d])
            else:
                np.abs(np.subtract(L[a:], R[a - d:w - d], out=h), out=h)
            np.add.reduce(h, axis=1, dtype=sums.dtype, out=sums[d, a - x0 + r:w - x0 + r])
    if grey and (2 * r + 1) * rows * 255 >= 2 ** 16:
        sums = sums.astype(np.int64)                 # a window's sum would not fit 16 bits
    cost = sums[:, :width].copy()                    # the window sums, 2r + 1 copies added
    for j in range(1, 2 * r + 1):
        cost += sums[:, j:j + width]
    cost = cost.astype(np.float32)                   # grey: whole numbers, exact below 2^24
    no_partner, count = (t[:, x0:, None] for t in _match_tables(D, w, r))
    cost /= count                                    # float32 S / count, as float64 then rounded (see below)
    np.copyto(cost, np.inf, where=no_partner)
    take = lambda k: np.take_along_axis(cost, np.clip(k, 0, D - 1)[None], axis=0)[0]
    if at_once:                                      # argmin over d (the first of ties)
        d0 = np.argmin(cost, axis=0)
        c0 = take(d0)
    else:                                            # the same, a plane at a time
        d0 = np.zeros((width, n), np.intp)
        c0 = cost[0].copy()
        for d in range(1, D):
            np.copyto(d0, d, where=cost[d] < c0)
            np.minimum(c0, cost[d], out=c0)
    if not subpixel:                                 # (C order, as the strips: later sums add in that order)
        return np.ascontiguousarray(d0.T, dtype=float)
    c_minus, c_plus = take(d0 - 1), take(d0 + 1)
    with np.errstate(invalid="ignore"):
        curve = c_minus - 2 * c0 + c_plus
        ok = (d0 > 0) & (d0 < D - 1) & np.isfinite(c_minus) & np.isfinite(c_plus) & (curve > 0)
        offset = np.where(ok, 0.5 * (c_minus - c_plus) / np.where(ok, curve, 1), 0.0)
    return np.ascontiguousarray((d0 + np.clip(offset, -0.5, 0.5)).T)


def column_disparities(strips, max_disparity: int = 30, block: int = 7, subpixel: bool = True,
                       at_once: bool | None = None) -> np.ndarray:
    """Disparity [px] of every column of the left strips, (N, W), by block matching.

    strips (N, 2, rows, W): left then right, grey. The left camera is on the
    left, so a wall point at column x of the left image is at x - d of the right:

        C[n, d, x] = mean over the block columns x' around x of Σ_rows |L[n, row, x'] - R[n, row, x' - d]|,

    columns x' < d (no partner) left out of the mean, C = inf where x < d.
    d = argmin_d C, refined by the vertex of the parabola through d - 1, d, d + 1. Grey levels
    (uint8) are summed in whole numbers, each mean rounded once to float32.

    ``at_once``: every disparity in one pass (quick for a few strips), or one disparity at a time
    over the whole batch (quick for many); None takes the first under 16 strips. The same
    disparities either way (the tests check; bench prints what each buys).
    """
    strips = np.asarray(strips)
    if strips.ndim != 4 or strips.shape[1] != 2:
        raise NavmemError(f"stereo strips must be (N, 2, rows, W), not {strips.shape}")
    n, _, rows, w = strips.shape
    check_range("column_disparities", "max_disparity", max_disparity, 0, w - 1, integer=True)
    return _batched(lambda s: _disparities(s, max_disparity + 1, block // 2, subpixel, at_once=at_once), strips)


def depth_from_disparity(disparity, focal_px: float, baseline: float, max_range: float = np.inf) -> np.ndarray:
    """Depth Z = f·B/d [m] from disparity d [px], focal length f [px] and baseline B [m]; d <= 0 and
    depths beyond it read as max_range [m]."""
    d = np.asarray(disparity, float)
    z = np.where(d > 0, focal_px * baseline / np.where(d > 0, d, 1.0), max_range)
    return np.minimum(z, max_range)


def _band_medians(values, n_bands: int) -> np.ndarray:
    """Median of (N, W) per-column values in n_bands column bands (numpy.array_split's), (N, n_bands):
    the first W % n_bands bands one column wider than the rest, each group in one np.median call."""
    values = np.asarray(values, float)
    n, (q, extra) = len(values), divmod(values.shape[1], n_bands)
    wide, narrow = values[:, :extra * (q + 1)], values[:, extra * (q + 1):]
    return np.concatenate([np.median(wide.reshape(n, extra, q + 1), axis=2),
                           np.median(narrow.reshape(n, n_bands - extra, q), axis=2)], axis=1)


def distance_profiles(strips, focal_px: float, baseline: float, settings: ViewSettings | None = None) -> np.ndarray:
    """Distance profile [m] of every stereo strip: the median stereo depth in each column band, (N, n_bands).

    A left-image column x can try only the disparities d <= x, so in the first max_disparity // 3
    columns the right image is matched against the left instead (the strips swapped and mirrored):
    the depth of a point a little further right (docs/guide/pim.rst). The median shrugs off the
    mismatches left.
    """
    s = settings or ViewSettings()
    D, w = s.max_disparity, np.shape(strips)[-1]
    disparity = column_disparities(strips, D, s.block)
    c = D // 3
    edge = min(c + D + s.block, w)                            # those columns, their partners and windows
    mirrored = np.asarray(strips)[:, ::-1, :, edge - 1::-1]   # (right, left), columns edge-1 .. 0
    if len(mirrored) and c:                                   # only its last c columns are wanted
        disparity[:, :c] = _batched(lambda m: _disparities(m, D + 1, s.block // 2, True, edge - c), mirrored)[:, ::-1]
    return _band_medians(depth_from_disparity(disparity, focal_px, baseline, s.max_range), s.n_bands)


def true_profiles(depth, settings: ViewSettings | None = None) -> np.ndarray:
    """The same profile from the renderer's true column depths (N, W) [m]: the ground truth."""
    s = settings or ViewSettings()
    return _band_medians(np.minimum(depth, s.max_range), s.n_bands)


class ViewClassifier:
    """Class of view: the Kohonen VQ unit nearest to the log distance profile (Figure 2.2); the log
    makes 10 cm matter more near a wall than far down a corridor."""

    def __init__(self, vq: KohonenVQ, settings: ViewSettings):
        self.vq, self.settings = vq, settings

    @classmethod
    def fit(cls, profiles, rng: np.random.Generator, settings: ViewSettings | None = None) -> ViewClassifier:
        """Cluster training profiles (N, n_bands) [m] into settings.n_classes classes of view."""
        s = settings or ViewSettings()
        return cls(KohonenVQ.fit(np.log(profiles), s.n_classes, rng, s.epochs), s)

    def predict(self, profiles) -> np.ndarray:
        """Class of view, 0 .. K-1, of every profile (N, n_bands) [m]."""
        return self.vq.predict(np.log(profiles))

    def __repr__(self):
        return f"ViewClassifier(K = {self.settings.n_classes} classes of view over {self.settings.n_bands} bands)"


# -- The module: both classifiers ---------------------------------------------


class ProcessingImageModule:
    """Region Classifier + View Classifier: a stereo pair -> (class of region, class of view).

    >>> region, view = pim.classify(left, right)     # (N, 100, 100, 3) uint8 batches, or one pair
    >>> pim.classes[region[0]]                        # class of region -> its name
    >>> label, view = pim.classify_view(world.see())  # or the name at once

    The class of region is an index into ``pim.classes`` (the map's classes_of_region). The lab
    trains a module on labelled views (its train_pim). ``confusion``: counts of (true class of
    region, class read) on views it did not learn from, the coordinator's observation model's source.
    """

    def __init__(self, map: Map, region: RegionClassifier, view: ViewClassifier,
                 camera: CameraSettings | None = None, confusion=None):
        self.map = map
        self.cameras = StereoCameras(map, camera)
        self.region, self.view = region, view
        self.classes = classes_of_region(map)
        """The classes of region the Region Classifier tells apart (its outputs index them)."""
        if confusion is not None and np.shape(confusion) != (len(self.classes),) * 2:
            raise NavmemError(f"the confusion of the classes of region is {len(self.classes)} x "
                              f"{len(self.classes)} on map {map.name!r}, not {np.shape(confusion)}")
        self.confusion = None if confusion is None else np.asarray(confusion)
        """C[i, j]: views of class of region i read as j, on views the module did not learn from (or None)."""

    def profiles(self, strips) -> np.ndarray:
        """Distance profiles [m] of stereo strips (N, 2, rows, W)."""
        s = self.cameras.settings
        return distance_profiles(strips, s.focal_px, s.baseline, self.view.settings)

    def prepare(self, left, right) -> tuple:
        """Reduced images and grey strips of a batch of stereo pairs, as the training views were made."""
        left, right = np.asarray(left), np.asarray(right)
        s = self.cameras.settings
        if left.shape != right.shape or left.ndim != 4 or left.shape[1:] != (s.height, s.width, 3):
            raise NavmemError(f"classify takes left and right images of shape (N, {s.height}, {s.width}, 3) "
                              f"or ({s.height}, {s.width}, 3), not {left.shape} and {right.shape}")
        images = self.cameras.reduce(np.stack([left, right], axis=1))       # (N, 2, 10, 10, 3)
        a, b = self.view.settings.rows
        return images, np.stack([grey_levels(left[:, a:b]), grey_levels(right[:, a:b])], axis=1)

    def classify(self, left, right) -> tuple:
        """Class of region (an index into ``classes``) and class of view of stereo pairs: left, right
        (N, 100, 100, 3) uint8 batches give two (N,) arrays; one pair (100, 100, 3) two ints."""
        single = np.ndim(left) == 3
        if single:
            left, right = np.asarray(left)[None], np.asarray(right)[None]
        images, strips = self.prepare(left, right)
        region, view = self.region.predict(images), self.view.predict(self.profiles(strips))
        return (int(region[0]), int(view[0])) if single else (region, view)

    def region_confusion(self) -> np.ndarray:
        """``confusion``, the coordinator's observation model's source; NavmemError when there is none."""
        if self.confusion is None:
            raise NavmemError(f"{self!r} has no measured confusion of its classes of region: give it one "
                              "(confusion=), or give the Coordinator its own")
        return self.confusion

    def classify_view(self, view: StereoView) -> tuple:
        """(class of region, class of view) of what the cameras saw: ``pim.classify_view(world.see())``;
        the class of region as its name in pim.classes ("curve left")."""
        region, k = self.classify(view.left, view.right)
        return self.classes[region], k

    def __repr__(self):
        return (f"ProcessingImageModule(map {self.map.name!r}, {len(self.classes)} classes of region, "
                f"{self.region!r}, {self.view!r})")


# =============================================================================
# 5. Learning core: tabular Q-learning, exploration, Dyna, SMDP
# =============================================================================
# The paper's behaviours learn with Q-learning (its eq. 1, alpha = 0.45,
# gamma = 0.8) and speed it up by "updating several cells at once, as in
# Dyna"; the upper level chooses among behaviours that last several steps,
# which is SMDP Q-learning. Each rule is a short pure function.


EXPLORATION_SCHEDULES = {"exponential": "e^(-n / scale)", "inverse": "scale / (scale + n)"}
"""The smooth exploration schedules of LearningSettings.exploration, and their formulas."""


@dataclass(frozen=True)
class LearningSettings:
    """Q-learning settings (the paper's alpha and gamma; the rest is ours)."""

    alpha: float = 0.45
    """Learning rate, as in the paper."""
    gamma: float = 0.8
    """Discount factor, as in the paper."""
    exploration_scale: float = 1000.0
    """The paper explores with probability e^-n; with n counting steps that is gone
    after a handful, so we use e^(-n / exploration_scale) [steps]."""
    model_outcomes: int = 10
    """Dyna: outcomes the model keeps of each (state, action), one drawn per planning update
    (1 = Dyna-Q's last-outcome model, which treats the aliased world as deterministic)."""
    planning_steps: int = 5
    """Dyna: simulated updates from the learned model after every real step (0 = plain Q-learning)."""
    planner: str = "dyna"
    """Which cells the planning updates (a planner of VARIANTS): "dyna", remembered pairs at random."""
    priority_threshold: float = 1e-3
    """Prioritised sweeping: a pair joins the queue only if its priority exceeds this θ."""
    step_size_power: float = 0.0
    """κ of a step size by visit count, alpha / n(s, a)^κ: 0 keeps the paper's fixed alpha; above 0,
    the step_size rule "by_visits" of VARIANTS gives each pair's step."""
    exploration: str = "exponential"
    """The smooth exploration schedule, a key of EXPLORATION_SCHEDULES: "exponential" or "inverse"."""
    random_phase: float = 0.0
    """The paper's random phase: "the movement of the agent is initially random until the Q-table
    has a rather high number of non-zero values": random until this fraction of the reachable cells
    is non-zero (nonzero_fraction), then the smooth schedule from n = 0; 0 = no random phase."""

    def __post_init__(self):
        variant("planner", self.planner, "LearningSettings.planner")
        check_choice("LearningSettings", "exploration", self.exploration, tuple(EXPLORATION_SCHEDULES))
        check_range("LearningSettings", "priority_threshold", self.priority_threshold, 0.0, 1e6)
        check_range("LearningSettings", "step_size_power", self.step_size_power, 0.0, 1.0)
        if self.step_size_power:
            variant("step_size", "by_visits", "LearningSettings.step_size_power's rule")
        check_range("LearningSettings", "random_phase", self.random_phase, 0.0, 1.0, high_open=True)
        check_range("LearningSettings", "alpha", self.alpha, 0.0, 1.0, low_open=True)
        check_range("LearningSettings", "gamma", self.gamma, 0.0, 1.0)
        check_range("LearningSettings", "exploration_scale", self.exploration_scale, 0.0, 1e12, low_open=True)
        check_range("LearningSettings", "planning_steps", self.planning_steps, 0, 10_000, integer=True)
        check_range("LearningSettings", "model_outcomes", self.model_outcomes, 1, 100_000, integer=True)


def q_target(q, reward: float, s_next, gamma: float, terminal: bool) -> float:
    """The Q-learning target: R at a terminal transition, else R + gamma * max_a Q(S', a)."""
    return reward if terminal else reward + gamma * float(np.max(q[s_next]))


def q_update(q, s, a: int, reward: float, s_next, alpha: float, gamma: float, terminal: bool = False) -> float:
    """The new value of Q(S, A) after one transition (the paper's eq. 1):

        Q(S, A) + alpha * [R + gamma * max_a Q(S', a) - Q(S, A)]

    with target R alone when S' is terminal. ``q`` is indexed q[s][a]; the caller stores the value.
    """
    old = float(q[s][a])
    return old + alpha * (q_target(q, reward, s_next, gamma, terminal) - old)


def smdp_update(q, s, o: int, rewards: Sequence[float], s_next, alpha: float, gamma: float,
                terminal: bool = False) -> float:
    """The new value of Q(s, o) after behaviour o ran k = len(rewards) steps from s to s':

        Q(s, o) + alpha * [sum_{i<k} gamma^i r_{i+1} + gamma^k max_o' Q(s', o') - Q(s, o)]

    (Sutton, Precup and Singh 1999); with k = 1 this is q_update.
    """
    k = len(rewards)
    if k == 0:
        raise NavmemError("smdp_update needs the rewards of at least one step")
    ret = sum(gamma ** i * r for i, r in enumerate(rewards))
    target = ret if terminal else ret + gamma ** k * float(np.max(q[s_next]))
    old = float(q[s][o])
    return old + alpha * (target - old)


def greedy_action(values, rng: np.random.Generator) -> int:
    """argmax with ties broken at random: np.argmax would always pick the first,
    which biases a fresh all-zero table towards action 0."""
    values = np.asarray(values)
    best = np.flatnonzero(values == values.max())
    return int(best[0]) if len(best) == 1 else int(rng.choice(best))


def exploration_rate(n: int, scale: float, schedule: str = "exponential") -> float:
    """Probability of a random action after n learning steps: e^(-n / scale) ("exponential"),
    or scale / (scale + n) ("inverse")."""
    if schedule == "inverse":
        return scale / (scale + n)
    return math.exp(-n / scale)


def nonzero_fraction(q, visits) -> float:
    """The fraction of the reachable cells of ``q`` that are non-zero: cells (s, a) of every state s
    visited so far (``visits``, counts shaped like q), over all its actions. 0 before any visit."""
    seen = np.asarray(visits).sum(axis=-1) > 0
    cells = int(seen.sum()) * q.shape[-1]
    return float(np.count_nonzero(q[seen])) / cells if cells else 0.0


def choose_action(values, epsilon: float, rng: np.random.Generator) -> int:
    """epsilon-greedy: a uniformly random action with probability epsilon, else greedy_action."""
    if rng.random() < epsilon:
        return int(rng.integers(len(values)))
    return greedy_action(values, rng)


class Update(NamedTuple):
    """One change of a Q-table cell, as a trace records it (see dyna_q_step)."""

    kind: str
    """'real' (from a step the robot took) or 'planning' (replayed from the Dyna model)."""
    state: tuple
    action: int
    old: float
    new: float


def trace_recorder(trace):
    """The function that records an Update: trace.append for a list, trace itself for a function."""
    if trace is None:
        return None
    return trace.append if hasattr(trace, "append") else trace


class DynaModel:
    """Dyna-Q's model (Sutton and Barto, section 8.2): the outcomes seen of every (state, action),
    replayed for planning updates.

    Dyna-Q's own model keeps only the last outcome (a deterministic world); an aliased state's
    transitions are not deterministic, so with ``keep`` > 1 the model keeps the last ``keep``
    outcomes of each pair and planning draws one at random: a sample model. Planning updates only
    pairs really tried, with their real outcomes.
    """

    def __init__(self, keep: int = 1):
        check_range("DynaModel", "keep", keep, 1, 100_000, integer=True)
        self.keep = keep
        self.outcomes = {}          # (s, a) -> [(reward, s_next, terminal), ...], the last `keep`
        self.last = None
        """The (state, action) learned last: the real step that prioritised sweeping works back from."""
        self.step_sizes = None
        """None: planning uses the alpha given to plan; (alpha0, visits, kappa): each cell's own step by
        the step_size rule "by_visits" (set by a learner with step_size_power > 0)."""

    def step_size(self, alpha: float, s, a: int) -> float:
        """The step of an update of pair (s, a): ``alpha``, or with step_sizes the pair's own step."""
        if self.step_sizes is None:
            return alpha
        alpha0, visits, kappa = self.step_sizes
        return variant("step_size", "by_visits", "DynaModel.step_sizes")(alpha0, int(visits[s][a]), kappa)

    def learn(self, s, a: int, reward: float, s_next, terminal: bool) -> None:
        """Model(S, A) <- (R, S', terminal), beside the keep - 1 outcomes before it."""
        self.last = (s, a)
        seen = self.outcomes.setdefault((s, a), [])
        seen.append((reward, s_next, terminal))
        if len(seen) > self.keep:
            del seen[0]

    def plan(self, q, n: int, alpha: float, gamma: float, rng: np.random.Generator, trace=None) -> list:
        """n planning updates of ``q`` (in place) from remembered transitions; returns the cells touched.
        ``trace`` (a list or a function) gets an Update("planning", ...) for every one."""
        if not self.outcomes or n == 0:
            return []
        keys = list(self.outcomes)
        touched = []
        record = trace_recorder(trace)
        for k in rng.integers(len(keys), size=n):
            s, a = keys[k]
            seen = self.outcomes[(s, a)]
            reward, s_next, terminal = seen[rng.integers(len(seen))] if len(seen) > 1 else seen[0]
            old = float(q[s][a])
            q[s][a] = q_update(q, s, a, reward, s_next, self.step_size(alpha, s, a), gamma, terminal)
            touched.append((s, a))
            if record:
                record(Update("planning", s, a, old, float(q[s][a])))
        return touched

    def __len__(self):
        return len(self.outcomes)

    def __repr__(self):
        return f"DynaModel({len(self)} remembered (state, action) pairs, up to {self.keep} outcomes each)"


def _dyna_model(settings: LearningSettings) -> DynaModel:
    return DynaModel(settings.model_outcomes)


register_variant("planner", "dyna", _dyna_model)


def new_model(settings: LearningSettings) -> DynaModel:
    """The planning model that settings.planner asks for (a planner of VARIANTS; "dyna": a DynaModel)."""
    return variant("planner", settings.planner, "LearningSettings.planner")(settings)


def dyna_q_step(q, model: DynaModel, s, a: int, reward: float, s_next, terminal: bool,
                settings: LearningSettings, rng: np.random.Generator, trace=None) -> list:
    """One real step of Dyna-Q: the Q update, the model update, then planning_steps planning updates
    (by the model's planner: random replay, or prioritised sweeping from this step).

    With planning_steps = 0 it is exactly plain Q-learning (no random draws). Returns the cells touched;
    ``trace`` (a list or a function) gets an Update for every update, in order.
    """
    old = float(q[s][a])
    q[s][a] = q_update(q, s, a, reward, s_next, settings.alpha, settings.gamma, terminal)
    record = trace_recorder(trace)
    if record:
        record(Update("real", s, a, old, float(q[s][a])))
    if settings.planning_steps == 0:
        return []
    model.learn(s, a, reward, s_next, terminal)
    return model.plan(q, settings.planning_steps, settings.alpha, settings.gamma, rng, trace)


# =============================================================================
# 6. Memory: the turned angle
# =============================================================================
# "A real scalar number initialised to zero at the beginning of each behaviour
# and defined turned angle. When the agent turns around its rotational axes, the
# turned angle is updated with the rotational angle due to the action ... we
# subdivided the 360-degree angle into an equal number of arcs."


def turned_angle_class(angle: float, arcs: int) -> int:
    """The class of turned angle: which of ``arcs`` equal arcs of 360 degrees holds ``angle`` [rad].
    Arc k covers [k, k+1) * 2 pi / arcs of the angle wrapped into [0, 2 pi): -1 degree is in the
    last arc. One arc means no memory."""
    check_range("turned_angle_class", "arcs", arcs, 1, 3600, integer=True)
    turn = 2.0 * math.pi
    wrapped = angle % turn
    k = int(wrapped / turn * arcs)
    return min(k, arcs - 1)        # wrapped can round up to 2 pi itself for a tiny negative angle


class TurnedAngle:
    """The turned-angle memory of one behaviour activation."""

    def __init__(self, arcs: int = 8):
        check_range("TurnedAngle", "arcs", arcs, 1, 3600, integer=True)
        self.arcs = arcs
        self.angle = 0.0            # [rad], signed: left turns positive

    def reset(self) -> None:
        """Back to zero: a behaviour was activated."""
        self.angle = 0.0

    def update(self, rotation: float) -> int:
        """Add one step's rotation [rad] (Step.rotation); returns the new class."""
        self.angle += rotation
        return self.class_of_turned_angle

    @property
    def class_of_turned_angle(self) -> int:
        """The class of turned angle now (0 .. arcs-1)."""
        return turned_angle_class(self.angle, self.arcs)

    def __repr__(self):
        return (f"TurnedAngle({math.degrees(self.angle):.1f} deg, class {self.class_of_turned_angle} "
                f"of {self.arcs} arcs)")


# -- The belief over places: memory at the upper level --------------------------
# On alike regions one look does not tell where the robot is; a memory of what it
# saw and how it moved does. A place is (region, side entered by); the belief b is
# a probability vector over places(map). After every crossing: predict from the
# exit the robot left by, relative to facing in (it has no compass: left, straight,
# right or back), then update from the class of region seen on entering. A
# discrete Bayes filter (Thrun, Burgard & Fox, Probabilistic Robotics, ch. 2).


def places(map: Map) -> tuple:
    """Every place of the map: (region label, side entered by), in reading order, sides N E S W."""
    return tuple((reg.label, side) for reg in map.regions for side in "NESW" if side in reg.openings)


def start_belief(map: Map, start=None, entry: str | None = None) -> np.ndarray:
    """The belief before any move: certain at (start, entry) when both are known, uniform over the
    start's sides when only the region is, over the places entered by ``entry`` when only the side
    is (a compass tells it), over every place when nothing is."""
    where = places(map)
    if start is None:
        mask = np.array([entry is None or side == entry for _, side in where], float)
        if not mask.any():
            raise NavmemError(f"no region of map {map.name!r} can be entered by side {entry!r}")
        return mask / mask.sum()
    label = (start if isinstance(start, Region) else map.region(start)).label    # one the map lacks: an error
    if entry is not None and (label, entry) not in where:
        raise NavmemError(f"region {label} cannot be entered by side {entry!r}; its sides are "
                          + ", ".join(map.region(label).openings))
    mask = np.array([lab == label and (entry is None or side == entry) for lab, side in where], float)
    return mask / mask.sum()


def place_moves(map: Map, exits=RELATIVE_EXITS) -> np.ndarray:
    """M[i, k] = the place (its index in places(map)) that leaving place i by exits[k] leads to, -1
    where that side is a wall, (P, len(exits)) integers: the transition T[j, i] = 1 for j = M[i, k],
    one number a place instead of a P x P matrix. exits: RELATIVE_EXITS (the paper's robot) or "NESW"
    (with a compass)."""
    where = places(map)
    index = {x: k for k, x in enumerate(where)}
    out = np.full((len(where), len(exits)), -1, dtype=np.int64)
    for i, (label, entry) in enumerate(where):
        nb = map.neighbours(label)
        for k, exit in enumerate(exits):
            side = exit_side(entry, exit)
            if side in nb:
                out[i, k] = index[(nb[side].label, OPPOSITE_SIDE[side])]
    return out


def _normalised(out: np.ndarray, why: str = "no place the robot may be in could have made that move (the belief "
                "after the predict step sums to 0): the move or the map is not the robot's") -> np.ndarray:
    total = out.sum()
    if not np.isfinite(total) or total <= 0.0:
        raise NavmemError(why)
    return out / total


def belief_predict(belief, transition) -> np.ndarray:
    """The predict step: b̄(x') = Σ_x P(x' | x, o) · b(x), i.e. b̄ = T @ b.

    Raises NavmemError when no place the robot may be in could make the move (b̄ sums to 0)."""
    return _normalised(np.asarray(transition, float) @ np.asarray(belief, float))


def belief_move(belief, across) -> np.ndarray:
    """The same predict step for a move that leads every place to one place: b̄(x') = Σ b(x) over
    the x with across[x] = x' (a column of place_moves; -1: x cannot move so), in O(P), not O(P²)."""
    b, across = np.asarray(belief, float), np.asarray(across)
    fits = across >= 0
    return _normalised(np.bincount(across[fits], weights=b[fits], minlength=len(b)))


def observation_model(confusion, place_class, floor: float = 0.005) -> np.ndarray:
    """L[z, x] = P(z | x): the chance that the class of region z is seen in place x, (Z, P).

    From the Region Classifier's confusion C (true class x seen class, counts on held-out views):
    P(z | c) = max(C[c, z] / Σ_z' C[c, z'], floor), renormalised over z, and x's class c =
    place_class[x]. The floor keeps every place possible after any misread; a class never tested
    is uniform."""
    C = np.asarray(confusion, float)
    check_range("observation_model", "floor", floor, 0.0, 1.0, low_open=True, high_open=True)
    if C.ndim != 2 or C.shape[0] != C.shape[1] or (C < 0).any() or not np.isfinite(C).all():
        raise NavmemError(f"a confusion matrix is square, of counts >= 0, not of shape {C.shape}")
    rows = C.sum(axis=1, keepdims=True)
    P = np.where(rows > 0, C / np.where(rows > 0, rows, 1.0), 1.0 / len(C))
    P = np.maximum(P, floor)
    P /= P.sum(axis=1, keepdims=True)
    return P[np.asarray(place_class, np.int64)].T


def belief_update(belief, likelihood) -> np.ndarray:
    """The update step on a percept z: b(x) = η · P(z | x) · b̄(x), η = 1 / Σ_x P(z | x) · b̄(x).

    ``likelihood`` is the row L[z] of observation_model. Raises NavmemError (never NaN) when the
    percept has probability 0 in every place the robot may be in."""
    b, L = np.asarray(belief, float), np.asarray(likelihood, float)
    if L.shape != b.shape:
        raise NavmemError(f"the likelihood has {L.shape} values, the belief {b.shape}: one a place")
    return _normalised(L * b, "the percept has probability 0 in every place the robot may be in: floor the "
                              "observation model (observation_model's floor) so that a misread stays possible")


# -- Moving to find out where one is ----------------------------------------------
# While the belief is spread, a move is worth what it tells: the coordinator may
# pick the exit whose crossing is expected to leave the least uncertainty.


def belief_entropy(belief) -> float:
    """H(b) = -Σ_x b(x) log2 b(x) [bits], 0 log 0 = 0: 0 when the place is certain, log2 P when uniform."""
    b = np.asarray(belief, float)
    b = b[b > 0]
    return float(-(b * np.log2(b)).sum())


def expected_entropy(belief, across, observation) -> float:
    """The entropy expected after trying a move (``across``: its column of place_moves) and seeing
    the class of region on the other side (``observation``: L of observation_model):

        m = Σ_x b(x) over the places that can make the move,
        b̄ = the moved belief / m,   P(z) = Σ_x L[z, x] b̄(x),   b_z = L[z] · b̄ / P(z),
        E[H] = (1 - m) · H(b) + m · Σ_z P(z) · H(b_z)

    Where the side is a wall the robot stays and learns nothing: that share keeps H(b).
    """
    b, across = np.asarray(belief, float), np.asarray(across)
    fits = across >= 0
    moved = np.bincount(across[fits], weights=b[fits], minlength=len(b))
    m = float(moved.sum())
    if m <= 0.0:
        return belief_entropy(b)
    joint = np.asarray(observation, float) * (moved / m)                 # (Z, P): P(z, x')
    seen = joint.sum(axis=1)
    after = sum(p * belief_entropy(row / p) for row, p in zip(joint, seen) if p > 0)
    return (1.0 - m) * belief_entropy(b) + m * after


def information_move(belief, moves: dict, observation):
    """The move that is expected to tell most about where the robot is: argmin over the moves s of
    expected_entropy(b, moves[s], L), ``moves`` {move: its column of place_moves} (the first listed
    wins a tie: entropies 1e-9 bits apart tie, whatever order the places are summed in)."""
    if not moves:
        raise NavmemError("information_move needs at least one move to choose among")
    return min(moves, key=lambda s: round(expected_entropy(belief, moves[s], observation), 9))


class PlaceBelief:
    """The upper level's memory of where it is: a belief over the map's places, which owns its steps:
    ``PlaceBelief(map, L)`` (L of observation_model), then reset() (unknown start: uniform), update(z)
    (saw class of region z, facing in), predict("left") (left by the side left of facing in), ...
    compass=True moves by sides N, E, S, W instead (an easier variant than the paper's robot). Every
    step costs time and memory in proportion to the places."""

    def __init__(self, map: Map, observation, compass: bool = False):
        self.map, self.places = map, places(map)
        self.exits = tuple("NESW") if compass else RELATIVE_EXITS          # its moves: relative, or sides
        self.moves = place_moves(map, self.exits)
        self.observation = np.asarray(observation, float)
        if self.observation.ndim != 2 or self.observation.shape[1] != len(self.places):
            raise NavmemError(f"the observation model is (classes of region, {len(self.places)} places) on map "
                              f"{map.name!r}, not {self.observation.shape}")
        self._region = np.array([map.region(label).index for label, _ in self.places])
        index = {x: k for k, x in enumerate(self.places)}
        self._turned = np.array([index.get((label, OPPOSITE_SIDE[side]), k)       # reorient's places
                                 for k, (label, side) in enumerate(self.places)])
        self.p = start_belief(map)                                            # one probability a place

    def reset(self, start=None, entry: str | None = None) -> np.ndarray:
        """Start again: certain at (start, entry), over start's sides, or uniform (start_belief)."""
        self.p = start_belief(self.map, start, entry)
        return self.p

    def _column(self, exit: str) -> np.ndarray:
        if exit not in self.exits:
            raise NavmemError(f"this belief moves by {', '.join(self.exits)}, not by {exit!r}")
        return self.moves[:, self.exits.index(exit)]

    def predict(self, exit: str) -> np.ndarray:
        """The predict step for leaving by ``exit``; NavmemError when no place fits."""
        self.p = belief_move(self.p, self._column(exit))
        return self.p

    def reorient(self) -> np.ndarray:
        """After a go-away backed the robot across a border it faces the side it came in by: every place
        (r, e) becomes (r, the side across from e) where that is open, so that straight on is the way
        back; where it is a wall the place stays (and the robot turns round to face in)."""
        self.p = np.bincount(self._turned, weights=self.p, minlength=len(self.p))
        return self.p

    def update(self, z: int) -> np.ndarray:
        """The update step on the class of region z (an index into the observation model's rows)."""
        self.p = belief_update(self.p, self.observation[z])
        return self.p

    def region_probability(self, region) -> float:
        """P(the robot is in ``region``), any side: what it stops on when it is the target."""
        index = (region if isinstance(region, Region) else self.map.region(region)).index
        return float(self.p[self._region == index].sum())

    def most_likely(self) -> tuple:
        """(Region, side entered by, probability) of its most likely place."""
        k = int(np.argmax(self.p))
        return self.map.region(self.places[k][0]), self.places[k][1], float(self.p[k])

    def information_move(self, exits) -> str:
        """Of ``exits`` (its moves), the one expected to tell most (information_move)."""
        return information_move(self.p, {exit: self._column(exit) for exit in exits}, self.observation)

    def __repr__(self):
        region, side, p = self.most_likely()
        return f"PlaceBelief({len(self.places)} places, most likely {region.label} entered by {side}, {p:.2f})"


# =============================================================================
# 7. Behaviours: the lower level's plugins
# =============================================================================
# A behaviour is a passive module: a few constants that say what it is for.
# The coordinator finds them (in navmem's own behaviours/ folder, installed as
# navmem_behaviours, and in any installed package that lists a module under
# the entry-point group "navmem.behaviours"), checks them, registers them and
# runs them. A behaviour module declares:
#
#     NAME          unique name, e.g. "cross_corridor"
#     REGION_KINDS  the region kinds it applies to, e.g. ("corridor",)
#     INPUTS        SIGHT ("at sight": class of view + class of contact),
#                   BLIND (class of contact + class of turned angle) or
#                   SIGHT_AND_MEMORY (all three)
#     ENTRY         "any", or for a three-way crossing where its wall is as the
#                   robot comes in: "wall_ahead" (the stem), "wall_left", "wall_right"
#     EXIT          "straight", "left", "right", "back" (out by the side it came in by:
#                   a dead end's), or "away" (from a wall it hit)
#     ENDS          "region_left" (the region is left, or time-out) or
#                   "contact_released" (no wall felt for a few steps, or time-out)
#     REWARDS       optional: overrides of DEFAULT_REWARDS
#     TIMEOUT       optional: decisions before an activation is ended
#     ACTIONS       optional: the actions it chooses among, names from ACTION_NAMES
#                   (all of them by default); its Q-table has one column per action

SIGHT = ("class_of_view", "class_of_contact")   #: The INPUTS of a behaviour that sees, without memory.
BLIND = ("class_of_contact", "class_of_turned_angle")   #: INPUTS that feel and remember, without sight.
SIGHT_AND_MEMORY = ("class_of_view", "class_of_contact", "class_of_turned_angle")   #: All three INPUTS.
# A crossing's behaviours use all three; curves stay blind, as in the paper (docs/guide/learning.rst).
BEHAVIOUR_INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  #: What INPUTS may name.
BEHAVIOUR_ENTRIES = ("any", "wall_ahead", "wall_left", "wall_right")   #: What ENTRY may be: how it starts.
BEHAVIOUR_EXITS = ("straight", "left", "right", "back", "away")   #: What EXIT may be: where it leaves to.
BEHAVIOUR_ENDS = ("region_left", "contact_released")   #: What ENDS may be: when an activation ends.
DEFAULT_REWARDS = {
    "contact": -1.0,        # every decision that ends touching a wall
    "release": 0.5,         # the decision that moves away from a wall after a contact (less than a
                            # contact costs, so that bumping and backing off is no way to earn)
    "progress": 2.0,        # per metre of progress: towards the exit door, or away from the wall
    "step": 0.0,            # every decision (a cost here would make untried actions look best)
    "right_region": 10.0,   # leaving the region into the planned next one
    "wrong_region": -10.0,  # leaving it into another one
    "timeout": -5.0,        # running out of time
}  #: The rewards of a behaviour that overrides none (REWARDS): progress is paid as it is made.
PAPER_REWARDS = {
    "contact": -1.0,        # the paper: "negatively if the agent goes against the wall"
    "release": 0.5,
    "progress": 0.0,        # "the reward is zero if there are no collisions": no shaping by progress
    "step": 0.0,
    "right_region": 10.0,
    "wrong_region": -10.0,
    "timeout": 0.0,         # nothing for running out of time: "0 otherwise"
}  #: The sparse rewards the paper describes (BehaviourSettings(rewards="paper")).
MAX_REWARD = 1e6            #: A reward larger than this would overflow the Q-values' sums long before it taught
# The paper rewards a behaviour "negatively if the agent goes against the wall, otherwise
# positively"; DEFAULT_REWARDS make "otherwise" the progress it makes and pay the outcome when the
# region is left; PAPER_REWARDS is the sparse set the paper describes.
REWARD_SETS = {"default": DEFAULT_REWARDS, "paper": PAPER_REWARDS}
"""The named reward sets: BehaviourSettings.rewards picks one by name."""
REWARD_SET_NAMES = {"default": "DEFAULT_REWARDS", "paper": "PAPER_REWARDS"}
"""How a report names each set."""
DEFAULT_TIMEOUT = 150       #: Decisions before an activation is ended


class BehaviourError(NavmemError):
    """A behaviour module that breaks the contract."""


@dataclass(frozen=True)
class Behaviour:
    """What a behaviour module declares, checked (see check_behaviour)."""

    name: str
    region_kinds: tuple
    inputs: tuple
    entry: str
    exit: str
    ends: str
    rewards: dict
    timeout: int
    doc: str
    origin: str
    """Where it came from: the module's name and file, or its entry point."""
    actions: tuple = ACTION_NAMES
    """The actions it chooses among (ACTIONS); column k of its Q-table is actions[k]."""

    @property
    def at_sight(self) -> bool:
        """True when it looks (uses the class of view); "blind" ones only feel and remember."""
        return "class_of_view" in self.inputs

    def __repr__(self):
        way = "at sight" if self.at_sight else "blind"
        only = "" if self.actions == ACTION_NAMES else ", actions " + "/".join(self.actions)
        return (f"Behaviour({self.name!r}, {'/'.join(self.region_kinds)}, {way}, "
                f"entry {self.entry} -> exit {self.exit}{only})")


_DECLARED = ("NAME", "REGION_KINDS", "INPUTS", "ENTRY", "EXIT", "ENDS", "REWARDS", "TIMEOUT", "ACTIONS")


def behaviour_declaration(b) -> tuple:
    """(declared constants, where from, docstring) of a behaviour module or of a Behaviour."""
    if isinstance(b, Behaviour):
        rewards = {k: v for k, v in b.rewards.items() if DEFAULT_REWARDS.get(k) != v}
        values = (b.name, b.region_kinds, b.inputs, b.entry, b.exit, b.ends, rewards, b.timeout, b.actions)
        return dict(zip(_DECLARED, values)), b.origin, b.doc
    found = {key: getattr(b, key) for key in _DECLARED if hasattr(b, key)}
    return found, getattr(b, "__name__", repr(b)), getattr(b, "__doc__", None) or ""


def check_behaviour(b, origin: str | None = None) -> Behaviour:
    """Check a behaviour module (or a Behaviour) against the contract; return the Behaviour.

    Raises BehaviourError naming the module and listing every problem.
    """
    d, where, doc = behaviour_declaration(b)
    origin = origin or where
    d.setdefault("ENTRY", "any")
    d.setdefault("REWARDS", {})
    d.setdefault("TIMEOUT", DEFAULT_TIMEOUT)
    d.setdefault("ACTIONS", ACTION_NAMES)
    problems = [f"{key} is missing" for key in ("NAME", "REGION_KINDS", "INPUTS", "EXIT", "ENDS") if key not in d]

    def need(key, ok, what):
        if key in d and not ok(d[key]):
            problems.append(f"{key} = {d[key]!r}: {what}")

    need("NAME", lambda v: isinstance(v, str) and v.isidentifier() and v == v.lower(),
         "must be a lower-case identifier such as 'cross_corridor'")
    need("REGION_KINDS", lambda v: isinstance(v, tuple) and v and all(k in REGION_KINDS for k in v),
         "must be a non-empty tuple of " + ", ".join(REGION_KINDS))
    need("INPUTS", lambda v: isinstance(v, tuple) and v and len(set(v)) == len(v)
         and all(i in BEHAVIOUR_INPUTS for i in v),
         "must be a tuple of distinct inputs from " + ", ".join(BEHAVIOUR_INPUTS) + " (SIGHT or BLIND)")
    need("ENTRY", lambda v: v in BEHAVIOUR_ENTRIES, "must be one of " + ", ".join(BEHAVIOUR_ENTRIES))
    need("ENTRY", lambda v: v == "any" or d.get("REGION_KINDS") == ("three_way",),
         "only a three-way crossing has a wall to enter by; use 'any' for other kinds")
    need("EXIT", lambda v: v in BEHAVIOUR_EXITS, "must be one of " + ", ".join(BEHAVIOUR_EXITS))
    need("ENDS", lambda v: v in BEHAVIOUR_ENDS, "must be one of " + ", ".join(BEHAVIOUR_ENDS))
    need("ENDS", lambda v: (v == "contact_released") == (d.get("EXIT") == "away"),
         "a go-away behaviour (EXIT 'away') ends when the contact is released, every other one when "
         "the region is left")
    need("REWARDS", lambda v: isinstance(v, dict) and all(
        k in DEFAULT_REWARDS and isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
        and abs(x) <= MAX_REWARD for k, x in v.items()),
         "must map some of " + ", ".join(DEFAULT_REWARDS) + f" to numbers from {-MAX_REWARD:g} to {MAX_REWARD:g}")
    need("TIMEOUT", lambda v: isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 1_000_000,
         "must be a whole number of steps, 1 to 1000000")
    need("ACTIONS", lambda v: isinstance(v, tuple) and v and len(set(v)) == len(v) and all(
        isinstance(a, str) and a in ACTION_NAMES for a in v),
         "must be a non-empty tuple of distinct action names from " + ", ".join(ACTION_NAMES))
    if problems:
        raise BehaviourError(f"behaviour {origin}: " + "; ".join(problems))
    first_line = doc.strip().splitlines()[0] if doc.strip() else ""
    return Behaviour(d["NAME"], d["REGION_KINDS"], d["INPUTS"], d["ENTRY"], d["EXIT"], d["ENDS"],
                     {**DEFAULT_REWARDS, **d["REWARDS"]}, d["TIMEOUT"], first_line, origin, d["ACTIONS"])


def _behaviours_package():
    """navmem_behaviours: installed, or the behaviours/ folder of a checkout under that name."""
    folder = bundled_dir("navmem_behaviours", "behaviours")
    if "navmem_behaviours" in sys.modules:
        return sys.modules["navmem_behaviours"]
    import importlib.util
    spec = importlib.util.spec_from_file_location("navmem_behaviours", folder / "__init__.py",
                                                  submodule_search_locations=[str(folder)])
    package = importlib.util.module_from_spec(spec)
    sys.modules["navmem_behaviours"] = package
    spec.loader.exec_module(package)
    return package


def _behaviour_modules(entry_points: bool):
    """(module name, loader) of every behaviour plugin: navmem's own, then installed packages'."""
    import pkgutil
    package = _behaviours_package()
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            name = f"{package.__name__}.{info.name}"
            yield name, (lambda name=name: importlib.import_module(name))
    if entry_points:
        from importlib.metadata import entry_points as eps
        for ep in sorted(eps(group="navmem.behaviours"), key=lambda e: e.name):
            yield f"{ep.value} (entry point {ep.name!r})", ep.load


def _origin(module, name: str) -> str:
    path = getattr(module, "__file__", None)
    return f"{name} ({path})" if path else name


class BehaviourRegistry:
    """The behaviours the coordinator knows, by name; and the plugins that failed, by module.

    >>> registry = BehaviourRegistry.discover()
    >>> registry["cross_corridor"]
    """

    def __init__(self):
        self.behaviours = {}      # name -> Behaviour
        self.problems = []        # (module, message) of plugins that could not be registered

    def register(self, module, origin: str | None = None) -> Behaviour:
        """Check and add one behaviour module; a name taken by another module is an error naming both."""
        b = check_behaviour(module, origin)
        if b.name in self.behaviours:
            raise BehaviourError(f"two behaviours are called {b.name!r}: {self.behaviours[b.name].origin} keeps "
                                 f"the name, {b.origin} is skipped; rename it")
        self.behaviours[b.name] = b
        return b

    @classmethod
    def discover(cls, entry_points: bool = True) -> BehaviourRegistry:
        """Find, check and register navmem's behaviours and those of installed packages.

        A plugin that fails to import or breaks the contract is kept in
        ``problems`` (module name and message), as is one whose name is taken (navmem's own come
        first and keep theirs); the others are registered.
        """
        registry = cls()
        for module_name, load in _behaviour_modules(entry_points):
            try:
                module = load()
                registry.register(module, _origin(module, module_name))
            except BehaviourError as err:
                registry.problems.append((module_name, str(err)))
            except (Exception, SystemExit) as err:       # a plugin may raise anything while importing
                registry.problems.append((module_name,
                                          f"cannot be imported: {type(err).__name__}: {one_line(err)}"))
        return registry

    def for_region(self, kind: str) -> list:
        """The behaviours that apply to a region kind, in name order."""
        return [b for _, b in sorted(self.behaviours.items()) if kind in b.region_kinds]

    def __getitem__(self, name) -> Behaviour:
        try:
            return self.behaviours[name]
        except KeyError:
            raise NavmemError(f"no behaviour {name!r}; the behaviours are "
                              + ", ".join(sorted(self.behaviours))) from None

    def __len__(self):
        return len(self.behaviours)

    def __iter__(self):
        return iter(sorted(self.behaviours.values(), key=lambda b: b.name))

    def __repr__(self):
        bad = f", {len(self.problems)} broken" if self.problems else ""
        return f"BehaviourRegistry({len(self)} behaviours{bad})"


_REGISTRY = None            # the one registry, once discovered (see behaviour_registry)


def behaviour_registry(refresh: bool = False) -> BehaviourRegistry:
    """The one registry of behaviours: discovered on first use, then the same object every time
    (what takes a ``registry`` argument falls back to it). ``refresh=True`` discovers again, for a
    plugin written or changed while the REPL runs: ``behaviour_registry()["cross_corridor"]``."""
    global _REGISTRY
    if refresh:
        importlib.invalidate_caches()                       # see files written since the last look
        for name in [n for n in sys.modules if n.startswith("navmem_behaviours.")]:
            del sys.modules[name]                           # and read changed ones again
    if refresh or _REGISTRY is None:
        _REGISTRY = BehaviourRegistry.discover()
    return _REGISTRY


def as_behaviour(b) -> Behaviour:
    """b, or the behaviour of that name in the registry: every function taking a behaviour takes its name."""
    return behaviour_registry()[b] if isinstance(b, str) else b


# =============================================================================
# 8. Coordinator: activations, rewards and the upper level
# =============================================================================
# An activation runs one behaviour in one region, from the side the robot came
# in by ("entry") towards the side the route leaves by ("exit"). Sides are
# N, E, S, W of the tile; what a behaviour calls straight, left and right is
# relative to the robot coming in. In reading order:
#
#   Scenarios ......... relative_side, behaviour_fits, scenarios, entry_pose, wall_pose
#   Perception ........ GroundTruthPerception, PIMPerception
#   Activations ....... BehaviourSettings, new_q_table, behaviour_state, LoopBreaker,
#                       hold_action (the state), decision_reward (the reward),
#                       activation_ending (the ending), run_activation
#   Learning alone .... BehaviourLearner, train_behaviour
#   The upper level ... CoordinatorSettings, Task, Coordinator

def entry_behind(region: Region, theta: float, entry: str) -> str:
    """The side a robot heading ``theta`` [rad] comes into ``region`` by, as its heading tells: the
    opening behind it; ``entry`` if that side is a wall. A go-away that backed the robot across a
    border leaves the side it crossed ahead of it, not behind. The simulator's: the upper level reads
    no heading but its own odometry's (Coordinator.odometry)."""
    ahead = min("NESW", key=lambda side: abs(wrap_angle(theta - SIDE_HEADING[side])))
    behind = OPPOSITE_SIDE[ahead]
    return behind if behind in region.openings else entry


def behaviour_fits(b: Behaviour, region: Region, entry: str, exit: str | None) -> bool:
    """Does behaviour b take a robot that came into ``region`` by ``entry`` out by ``exit``?

    A go-away behaviour (EXIT 'away') fits any entry of its region kinds, with exit None; a
    turn-back one (EXIT 'back') the exit that is its entry.
    """
    if region.kind not in (b := as_behaviour(b)).region_kinds or entry not in region.openings:
        return False
    if b.exit == "away":
        return exit is None
    if exit is None or exit not in region.openings or relative_side(entry, exit) != b.exit:
        return False
    if b.entry != "any":                     # a three-way crossing: where is its wall?
        wall = next(side for side in "NESW" if side not in region.openings)
        rel = relative_side(entry, wall)
        return b.entry == {"straight": "wall_ahead", "left": "wall_left", "right": "wall_right"}.get(rel)
    return True


def scenarios(map: Map, b: Behaviour) -> list:
    """Every (region, entry, exit) of the map where behaviour b applies (exit None for go-away)."""
    out, b = [], as_behaviour(b)
    for reg in map.regions:
        for entry in reg.openings:
            exits = [None] if b.exit == "away" else list(reg.openings)
            out.extend((reg, entry, x) for x in exits if behaviour_fits(b, reg, entry, x))
    return out


def entry_pose(world: World, region: Region, entry: str, rng: np.random.Generator,
               depth: float = 0.15, spread: float = 0.25, heading_sd: float = math.radians(15)) -> Pose:
    """A pose just inside ``region`` by its ``entry`` side, heading in: depth [m] past the border,
    up to spread [m] off the corridor's middle, heading within N(0, heading_sd) [rad] of straight in."""
    ts = world.map.settings.tile_size
    heading = SIDE_HEADING[OPPOSITE_SIDE[entry]]            # travelling away from the entry side
    cx, cy = region.centre
    back = ts / 2 - depth                               # from the centre to the start, against the heading
    for _ in range(1000):
        side = rng.uniform(-spread, spread)
        x = cx - back * math.cos(heading) - side * math.sin(heading)
        y = cy - back * math.sin(heading) + side * math.cos(heading)
        if world.is_free(x, y):
            return Pose(x, y, wrap_angle(heading + rng.normal(0.0, heading_sd)))
    raise NavmemError(f"no free pose by the {SIDE_NAMES[entry]} side of region {region.label}")


def wall_pose(world: World, region: Region, rng: np.random.Generator) -> Pose:
    """A pose in ``region`` touching a wall: a random free pose driven straight ahead until it hits."""
    for _ in range(100):
        world.reset(world.random_pose(region.label, rng=rng))
        for _ in range(80):
            step = world.step("forward")
            if step.blocked:
                break
        if world.class_of_contact != NO_CONTACT and world.region is region:
            return world.pose
    raise NavmemError(f"found no pose touching a wall in region {region.label}")


class GroundTruthPerception:
    """Perception from the ground truth, for teaching and comparison: the true region, and a class of
    view from the true distances straight ahead and at both edges of the field of view, each near,
    middle or far (``limits``): 27 classes. PIMPerception gives the same answers from the cameras."""

    ground_truth = True
    n_views = 27
    limits = (0.6, 1.5)          # [m] near / middle / far

    def __init__(self, camera: CameraSettings | None = None):
        half = (camera or CameraSettings()).fov / 2
        self._angles = (half, 0.0, -half)                    # left edge, centre, right edge

    def __call__(self, world: World) -> tuple:
        """(label of the region, class of view) of the world's current pose."""
        return self.region_of(world), int(self.classes_of_view(world.map, [world.pose])[0])

    def classes_of_view(self, map: Map, poses) -> np.ndarray:
        """The class of view of every pose (N, 3) on ``map``, (N,): 9 x left + 3 x centre + right bins."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        th = poses[:, 2:3] + np.array(self._angles)                  # (N, 3): left edge, centre, right edge
        x, y = np.repeat(poses[:, 0], 3), np.repeat(poses[:, 1], 3)
        d = cast_rays(map.grid, map.settings.cell_size, x, y, np.cos(th).ravel(), np.sin(th).ravel()).distance
        bins = np.searchsorted(self.limits, d).reshape(-1, 3)
        return bins[:, 0] * 9 + bins[:, 1] * 3 + bins[:, 2]

    def region_of(self, world: World):
        """The label of the region the robot is in (the simulator's: the border-crossing event), alone
        (for blind behaviours, which need no class of view)."""
        region = world.region
        return region.label if region else None

    def class_of_region(self, world: World, entry: str) -> str:
        """The true class of region of the robot's region entered by ``entry`` (class_of_region)."""
        return class_of_region(world.map, world.region, entry)

    def __repr__(self):
        return f"GroundTruthPerception(ground truth: true region, {self.n_views} classes of view from true distances)"


class PIMPerception:
    """Perception through a trained Processing Image Module: class of region and class of view.

    >>> perceive = PIMPerception(pim, region="pim")     # pim: a trained ProcessingImageModule
    >>> label, class_of_view = perceive(world)
    >>> perceive.class_of_region(world, "S")       # what the coordinator's belief is updated with

    region: "pim" (the Region Classifier, from the cameras) or "truth" (the map: the ground-truth
    switch, the default); the label ``__call__`` and ``region_of`` give is the simulator's either
    way. view: "cameras" (the View Classifier) or "truth" (the same classes over the true depth, with
    no rendering: fast); one Q-table serves both.
    """

    def __init__(self, pim: ProcessingImageModule, region: str = "truth", view: str = "cameras"):
        check_choice("PIMPerception", "region", region, ("truth", "pim"))
        check_choice("PIMPerception", "view", view, ("cameras", "truth"))
        self.pim, self.region, self.view = pim, region, view
        self.n_views = pim.view.settings.n_classes

    @property
    def ground_truth(self) -> bool:
        """True when neither answer comes from the cameras."""
        return self.region == "truth" and self.view == "truth"

    def __call__(self, world: World) -> tuple:
        """(label of the region, class of view) of the world's current pose."""
        if self.view == "truth":
            ox, oy, dx, dy = self.pim.cameras.rays(world.pose)
            w = self.pim.cameras.settings.width
            depth = cast_rays(world.map.grid, world.map.settings.cell_size, ox[:w], oy[:w], dx[:w], dy[:w]).distance
            profile = true_profiles(depth[None], self.pim.view.settings)
            return self.region_of(world), int(self.pim.view.predict(profile)[0])
        seen = self.pim.cameras.render(world.pose)            # the module's own cameras, as it was trained
        a, b = self.pim.view.settings.rows                  # the View Classifier alone, as classify runs it
        strips = np.stack([grey_levels(seen.left[None, a:b]), grey_levels(seen.right[None, a:b])], axis=1)
        return self.region_of(world), int(self.pim.view.predict(self.pim.profiles(strips))[0])

    region_of = GroundTruthPerception.region_of

    def class_of_region(self, world: World, entry: str) -> str:
        """The class of region seen now (region="pim": the Region Classifier on the cameras' views;
        "truth": class_of_region of the true region entered by ``entry``)."""
        if self.region == "truth":
            return class_of_region(world.map, world.region, entry)
        return self.pim.classify_view(self.pim.cameras.render(world.pose))[0]

    def __repr__(self):
        return (f"PIMPerception(class of region from {'the ground truth' if self.region == 'truth' else 'the PIM'}, "
                f"{self.n_views} classes of view from {'the true depth' if self.view == 'truth' else 'the cameras'})")


@dataclass(frozen=True)
class BehaviourSettings:
    """How behaviours sense, remember and end (the paper gives none of these numbers)."""

    arcs: int = 8
    """Arcs of 360 degrees for the class of turned angle (45 degrees each); 1 means no memory."""
    release_steps: int = 3
    """A go-away activation ends after this many decisions without contact."""
    action_repeat: int = 4
    """Physics steps an action is held for, one decision, 1 to 100 (docs/guide/learning.rst)."""
    hold: int = 4
    """Most chunks of action_repeat steps one decision lasts while the behaviour's state (class of
    view, contact, turned angle) stays the same, 1 to 100: 1 = a fixed action_repeat."""
    loop_breaker: int = 3
    """Patience of the test policy's LoopBreaker: unrewarded decisions from one state in one
    activation before it tries that state's other actions in turn (0 = plain greedy)."""
    timeout_is_terminal: bool = False
    """False: a time-out is a truncation (the state holds no clock; Pardo et al. 2018): the last update
    bootstraps, no penalty. True: a terminal transition paying rewards["timeout"]."""
    end_on_contact: bool = False
    """End a crossing behaviour at its first contact (the coordinator then activates the go-away)."""
    region_frames: int = 1
    """An activation ends when this many decisions in a row see a neighbouring region: 1 with
    the true region; more with the Region Classifier, which errs near the borders."""
    rewards: str = "default"
    """The reward set, a key of REWARD_SETS ("default" or "paper"); a behaviour's own REWARDS apply on top."""

    def __post_init__(self):
        check_choice("BehaviourSettings", "rewards", self.rewards, tuple(REWARD_SETS))
        check_range("BehaviourSettings", "arcs", self.arcs, 1, 360, integer=True)
        check_range("BehaviourSettings", "release_steps", self.release_steps, 1, 1000, integer=True)
        check_range("BehaviourSettings", "action_repeat", self.action_repeat, 1, 100, integer=True)
        check_range("BehaviourSettings", "hold", self.hold, 1, 100, integer=True)
        check_range("BehaviourSettings", "loop_breaker", self.loop_breaker, 0, 1000, integer=True)
        check_range("BehaviourSettings", "region_frames", self.region_frames, 1, 100, integer=True)
        check_flag("BehaviourSettings", "timeout_is_terminal", self.timeout_is_terminal)
        check_flag("BehaviourSettings", "end_on_contact", self.end_on_contact)


def behaviour_rewards(b: Behaviour, reward_set: str = "default") -> dict:
    """The rewards behaviour b learns by under a named set: REWARD_SETS[reward_set], with the
    behaviour's own REWARDS overrides (the entries where b.rewards differs from DEFAULT_REWARDS) on top."""
    check_choice("behaviour_rewards", "reward_set", reward_set, tuple(REWARD_SETS))
    own = {k: v for k, v in as_behaviour(b).rewards.items() if DEFAULT_REWARDS.get(k) != v}
    return {**REWARD_SETS[reward_set], **own}


def _table_shape(b: Behaviour, n_views: int, arcs: int) -> tuple:
    return (n_views if "class_of_view" in b.inputs else 1, len(CONTACT_CLASSES),
            arcs if "class_of_turned_angle" in b.inputs else 1, len(b.actions))


def new_q_table(b: Behaviour, n_views: int, arcs: int) -> np.ndarray:
    """A zero Q-table: (class of view, class of contact - NO_CONTACT, class of turned angle, action of
    b.actions); an input the behaviour does not use has 1 class."""
    return np.zeros(_table_shape(as_behaviour(b), n_views, arcs))


def behaviour_state(b: Behaviour, class_of_view: int, contact: int, turned: int) -> tuple:
    """The Q-table cell of a behaviour: the inputs it uses, 0 for those it does not."""
    return (class_of_view if "class_of_view" in b.inputs else 0, contact - NO_CONTACT,
            turned if "class_of_turned_angle" in b.inputs else 0)


class Activation(NamedTuple):
    """One activation of a behaviour, as recorded for the figures."""

    behaviour: str
    region: str
    entry: str
    exit: str | None
    steps: int
    reward: float
    contacts: int
    """Decisions that ended touching a wall."""
    outcome: str
    """'right_region', 'wrong_region', 'released' (go-away), 'contact' (ended by one) or 'timeout'."""


def _progress_gauge(world: World, region: Region, exit: str | None):
    """A function of the world: how far the robot is from the exit door [m] (to be decreased),
    or, for a go-away behaviour, minus its clearance from the walls (to be decreased too)."""
    if exit is None:
        return lambda: -world.clearance()
    dx, dy = world.map.door(region.label, world.map.neighbours(region)[exit].label)
    return lambda: math.hypot(world.pose.x - dx, world.pose.y - dy)


class LoopBreaker:
    """Keeps a frozen greedy policy from looping forever in an aliased state (a memoryless policy can
    loop where two places look alike: Singh, Jaakkola and Jordan 1994). Once ``patience`` decisions
    from one state have earned nothing (reward <= 0) in this activation, that state takes its
    actions in order of value, those not yet taken there first. patience = 0: plain greedy."""

    def __init__(self, patience: int = 3):
        self.patience = patience
        self.stalls = {}            # state -> unrewarded decisions taken from it
        self.taken = {}             # state -> actions taken from it since it last tried them all

    def choose(self, values, s, rng: np.random.Generator) -> int:
        """The greedy action of ``values`` in state s, or the loop breaker's pick."""
        if not self.patience or self.stalls.get(s, 0) < self.patience:
            return greedy_action(values, rng)
        taken = self.taken.get(s, set())
        if len(taken) >= len(values):
            taken.clear()                           # all tried: start again from the best
        order = np.argsort(-np.asarray(values, dtype=float), kind="stable")
        return int(next(a for a in order if a not in taken))

    def record(self, s, a: int, reward: float) -> None:
        """Note the decision taken in s and what it earned."""
        self.taken.setdefault(s, set()).add(a)
        if reward <= 0:
            self.stalls[s] = self.stalls.get(s, 0) + 1

    def __repr__(self):
        return f"LoopBreaker(patience {self.patience}, {sum(self.stalls.values())} unrewarded decisions)"


def _looker(perceive, b: Behaviour, n_views: int):
    """What the behaviour needs of ``perceive``: a blind one only the region (view 0), which a
    perceive with a ``region_of`` method gives without classifying (or rendering) the view.
    A class of view that is no row of the behaviour's table is refused, naming both."""
    if not b.at_sight and hasattr(perceive, "region_of"):
        return lambda world: (perceive.region_of(world), 0)

    def look(world):
        seen = perceive(world)
        ok = isinstance(seen, (tuple, list)) and len(seen) == 2
        if ok and b.at_sight:
            view = seen[1]
            ok = isinstance(view, (int, np.integer)) and not isinstance(view, bool) and 0 <= view < n_views
        if not ok:
            raise NavmemError(f"behaviour {b.name}: the perception {perceive!r} gave {seen!r}; it must give "
                              f"(region label, class of view) with a class of view from 0 to {n_views - 1} "
                              f"(the rows of the behaviour's table)")
        return tuple(seen)
    return look


class Moment(NamedTuple):
    """What a watcher of run_activation is shown: after every physics step, and after every decision."""

    behaviour: str
    region: str
    """The region the activation runs in (the coordinator's belief)."""
    decision: int
    """Decisions of this activation so far, the current one included."""
    action: str
    class_of_view: int
    """As the behaviour saw it at its last look (0 for a blind behaviour, which does not look)."""
    class_of_contact: int
    turned_angle: float
    """Since the activation began [rad], left turns positive."""
    class_of_turned_angle: int
    reward: float | None
    """The reward of the last finished decision (None before the first)."""
    total: float
    """The activation's rewards so far."""
    ended: bool
    """True on the call after a decision (its reward now in ``reward``), False after a physics step."""
    outcome: str | None
    """How the activation ended, on its last call; None before."""


def hold_action(world: World, move: int, b: Behaviour, s: tuple, view: int, memory: TurnedAngle, look,
                region: Region, settings: BehaviourSettings, shown=None) -> tuple:
    """The state after one decision. Holds action ``move`` for chunks of settings.action_repeat
    physics steps, up to settings.hold chunks while the behaviour's state stays ``s`` (and the
    robot sees ``region``); the turned angle adds up every rotation. Returns (the last Step, the
    region seen, the class of view). ``view``: the class of view the decision was taken at;
    ``shown(step, view)`` is called after every physics step."""
    for _ in range(settings.hold):
        for _ in range(settings.action_repeat):
            step = world.step(move)
            memory.update(step.rotation)
            if shown is not None:
                shown(step, view)
        seen, view = look(world)
        if seen != region.label or behaviour_state(b, view, step.class_of_contact, memory.class_of_turned_angle) != s:
            break
    return step, seen, view


def decision_reward(rewards: dict, progress: float, contact: int, contact_before: int) -> float:
    """The reward of one decision, before its activation's ending:

        R = r_step + r_progress * progress  (+ r_contact if it ends touching a wall,
                                             or + r_release if it ends free after a contact)

    progress [m]: how much nearer the exit door the decision brought the robot (see _progress_gauge).
    """
    reward = rewards["step"] + rewards["progress"] * progress
    if contact != NO_CONTACT:
        reward += rewards["contact"]
    elif contact_before != NO_CONTACT:
        reward += rewards["release"]
    return reward


def activation_ending(b: Behaviour, settings: BehaviourSettings, decision: int, seen, target,
                      away: int, free: int, touching: bool) -> str | None:
    """The ending: how the activation ends after this decision, or None while it goes on.

    'right_region' or 'wrong_region' once ``away`` decisions in a row (settings.region_frames) saw a
    neighbouring region, ``seen`` the target or not; for a go-away behaviour 'released' once ``free``
    decisions in a row felt no wall (settings.release_steps); 'contact' on touching a wall with
    settings.end_on_contact; 'timeout' at decision b.timeout.
    """
    if b.ends == "region_left" and away >= settings.region_frames:
        return "right_region" if seen == target else "wrong_region"
    if b.ends == "contact_released" and free >= settings.release_steps:
        return "released"
    if touching and settings.end_on_contact and b.ends == "region_left":
        return "contact"
    return "timeout" if decision == b.timeout else None


def _check_q_table(b: Behaviour, q, settings: BehaviourSettings) -> None:
    """Refuse a Q-table that is not (classes of view, classes of contact, classes of turned angle,
    actions) for behaviour b; learning changes it in place, so it must be a numpy array itself."""
    shape = q.shape if isinstance(q, np.ndarray) else None
    want = _table_shape(b, shape[0] if shape and len(shape) == 4 else 0, settings.arcs)
    if shape != want or not want[0]:
        raise BehaviourError(f"behaviour {b.name}: its Q-table has shape {shape}, not (classes of view, "
                             f"{want[1]} classes of contact, {want[2]} classes of turned angle, {want[3]} actions): "
                             "make it with new_q_table(behaviour, n_views, settings.arcs)")


def run_activation(world: World, b: Behaviour, q: np.ndarray, perceive, region: Region, entry: str,
                   exit: str | None, rng: np.random.Generator, *, epsilon=0.0, learning: LearningSettings | None = None,
                   model: DynaModel | None = None, settings: BehaviourSettings | None = None,
                   watch=None, trace=None, visits=None) -> Activation:
    """Run behaviour b from the world's pose until its activation ends; learn when ``learning`` is given.

    Every decision: choose an action (epsilon: a probability, or a function of the decision
    number); hold it (hold_action); reward it (decision_reward, and the ending's reward); see
    whether the activation ends (activation_ending). With ``learning`` every decision is a Dyna-Q
    step on ``q`` and ``model`` (``visits``, shaped like q, counts them); without it the greedy
    policy has a LoopBreaker. ``watch(world, moment)`` is shown a Moment after every physics step
    and every decision; ``trace`` records every Q update (dyna_q_step).
    """
    settings, b = settings or BehaviourSettings(), as_behaviour(b)
    _check_q_table(b, q, settings)
    moves = [ACTION_NAMES.index(name) for name in b.actions]    # column k of the table drives moves[k]
    rewards = b.rewards if settings.rewards == "default" else behaviour_rewards(b, settings.rewards)
    target = world.map.neighbours(region)[exit].label if exit else None
    nearby = {n.label for n in world.map.neighbours(region).values()}
    gauge = _progress_gauge(world, region, exit)
    memory = TurnedAngle(settings.arcs)
    if learning is not None and model is None:
        model = new_model(learning)
    if learning is not None and visits is not None and learning.step_size_power:
        model.step_sizes = (learning.alpha, visits, learning.step_size_power)
    look = _looker(perceive, b, q.shape[0])
    breaker = LoopBreaker(settings.loop_breaker if learning is None else 0)
    seen, view = look(world)
    contact = world.class_of_contact
    s = behaviour_state(b, view, contact, memory.class_of_turned_angle)
    total, contacts, free, away, last, outcome = 0.0, 0, 0, 0, None, None

    def shown(step, view):
        watch(world, Moment(b.name, region.label, decision, ACTION_NAMES[a], view, step.class_of_contact,
                            memory.angle, memory.class_of_turned_angle, last, total, False, None))

    for decision in range(1, b.timeout + 1):
        eps = epsilon(decision) if callable(epsilon) else epsilon
        a = breaker.choose(q[s], s, rng) if eps == 0 else choose_action(q[s], eps, rng)
        before = gauge()
        step, seen, view = hold_action(world, moves[a], b, s, view, memory, look, region, settings,
                                       shown if watch is not None else None)
        touching = step.class_of_contact != NO_CONTACT
        reward = decision_reward(rewards, before - gauge(), step.class_of_contact, contact)
        contacts, free = contacts + touching, 0 if touching else free + 1
        away = away + 1 if seen in nearby else 0     # a region can only be left for a neighbour
        outcome = activation_ending(b, settings, decision, seen, target, away, free, touching)
        if outcome in ("right_region", "wrong_region") or (outcome == "timeout" and settings.timeout_is_terminal):
            reward += rewards[outcome]
        terminal = outcome is not None and (outcome != "timeout" or settings.timeout_is_terminal)
        s2 = behaviour_state(b, view, step.class_of_contact, memory.class_of_turned_angle)
        if learning is not None:
            step_rule = learning
            if visits is not None:
                visits[s][a] += 1
                if learning.step_size_power:            # this pair's own step, by its visits (model.step_sizes)
                    step_rule = dataclasses.replace(learning, alpha=model.step_size(learning.alpha, s, a))
            dyna_q_step(q, model, s, a, reward, s2, terminal, step_rule, rng, trace)
        breaker.record(s, a, reward)
        total += reward
        s, contact, last = s2, step.class_of_contact, reward
        if watch is not None:
            watch(world, Moment(b.name, region.label, decision, ACTION_NAMES[a], view, contact, memory.angle,
                                memory.class_of_turned_angle, last, total, True, outcome))
        if outcome is not None:
            break
    return Activation(b.name, region.label, entry, exit, decision, total, contacts, outcome)


SUCCESS_OUTCOMES = ("right_region", "released")
"""The outcomes of an activation that did what its behaviour is for."""


class BehaviourLearner:
    """One behaviour, its Q-table and Dyna model, learning alone as in the paper's Figures 4, 5 and 8:
    each activation starts at a random scenario of the behaviour (entry_pose, or wall_pose for a
    go-away), exploring by exploration_rate over the learner's decisions."""

    def __init__(self, map, behaviour: Behaviour, perceive=None, learning: LearningSettings | None = None,
                 settings: BehaviourSettings | None = None, seed=None):
        self.world = World(map, seed=seed)
        self.behaviour = behaviour = as_behaviour(behaviour)
        self.seed = seed
        """The seed of the learner's generator (None: the operating system's entropy)."""
        self.perceive = perceive or GroundTruthPerception()
        self.learning = learning or LearningSettings()
        self.settings = settings or BehaviourSettings()
        self.rng = np.random.default_rng(seed)
        self.q = new_q_table(behaviour, self.perceive.n_views, self.settings.arcs)
        self.model = new_model(self.learning)
        self.visits = np.zeros(self.q.shape, dtype=np.int64)
        """Real updates of every (state, action) so far (the step size by visit count, the random phase)."""
        self.phase_end = 0 if self.learning.random_phase == 0 else None
        """The decision at which the random phase ended (None while it lasts; 0 without one)."""
        self.iterations, self.asked = 0, 0     # decisions learned; the count the last learn() was to reach
        self.history = []           # the Activations while learning
        self.kept = None
        """train_behaviour(keep_best=...)'s best table on validation: {"q", "score", "iterations"}."""
        self.keep_best = 0
        """Validation scenarios of each keep_best test (0: none)."""
        self.live_q = None
        """While the learner acts by the kept table (a copy in q): the table learning goes on from
        (learn() takes it back; a saved learner keeps it as its table)."""
        self._scenarios = scenarios(self.world.map, behaviour)
        if not self._scenarios:
            raise NavmemError(f"behaviour {behaviour.name!r} applies nowhere on map {self.world.map.name!r}")

    def _start(self, rng):
        region, entry, exit = self._scenarios[rng.integers(len(self._scenarios))]
        if exit is None:
            self.world.reset(wall_pose(self.world, region, rng))
        else:
            self.world.reset(entry_pose(self.world, region, entry, rng))
        return region, entry, exit

    def learn(self, iterations: int = 10_000, progress=None, trace=None) -> list:
        """Learn for ``iterations`` more decisions (the paper's "10000 epochs"); returns their Activations,
        each recorded as it ends (a learner stopped by ``progress(done, goal)`` raising is whole). An
        activation is never cut: ``self.iterations`` counts every decision, up to one activation past the
        goal, so that learning to N and then on to M is the same run as learning to M.
        ``trace`` (a list or a function) gets an Update for every change of the Q-table."""
        check_range("learn", "iterations", iterations, 1, None, integer=True)
        if self.live_q is not None:                     # learning goes on from the live table
            self.q, self.live_q = self.live_q, None
        goal, new = self.iterations + iterations, []
        self.asked = goal
        while self.iterations < goal:
            region, entry, exit = self._start(self.rng)
            act = run_activation(self.world, self.behaviour, self.q, self.perceive, region, entry, exit, self.rng,
                                 epsilon=lambda k, n0=self.iterations: self._epsilon(n0 + k),
                                 learning=self.learning, model=self.model, settings=self.settings, trace=trace,
                                 visits=self.visits)
            self.iterations += act.steps
            new.append(act)
            self.history.append(act)
            if progress:
                progress(self.iterations, goal)
        return new

    def _epsilon(self, n: int) -> float:
        """The exploration probability of learning decision n (counted from 1 over the learner's life):
        1 during the random phase, then the smooth schedule counted from its end."""
        lr = self.learning
        if self.phase_end is None:
            if nonzero_fraction(self.q, self.visits) < lr.random_phase:
                return 1.0
            self.phase_end = n - 1
        return exploration_rate(n - self.phase_end, lr.exploration_scale, lr.exploration)

    def test(self, activations: int = 50, seed=None) -> list:
        """Run ``activations`` from random scenarios with exploration off and no learning."""
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(activations):
            region, entry, exit = self._start(rng)
            out.append(run_activation(self.world, self.behaviour, self.q, self.perceive, region, entry, exit,
                                      rng, epsilon=0.0, settings=self.settings))
        return out

    def act_by_kept(self) -> None:
        """Act by the kept table (a copy of it in q), keeping the live one in live_q for learning."""
        if self.kept is not None and self.live_q is None:
            self.live_q, self.q = self.q, self.kept["q"].copy()

    def success_rate(self, activations: int, seed=None) -> float:
        """Fraction of ``activations`` test activations (exploration off) that did what the behaviour is for."""
        return sum(a.outcome in SUCCESS_OUTCOMES for a in self.test(activations, seed)) / activations

    def __repr__(self):
        asked = f" ({self.asked} asked: an activation is never cut)" if 0 < self.asked < self.iterations else ""
        return (f"BehaviourLearner({self.behaviour.name!r}, {self.iterations} iterations{asked}, "
                f"{len(self.history)} activations, table {self.q.shape})")


def train_behaviour(map, behaviour: Behaviour, iterations: int = 10_000, perceive=None, seed=0,
                    every: int = 1000, learning: LearningSettings | None = None,
                    settings: BehaviourSettings | None = None, progress=None, keep_best: int = 0,
                    learner: BehaviourLearner | None = None, after_block=None) -> BehaviourLearner:
    """Learn a behaviour for ``iterations`` decisions in all, in blocks of ``every``.

    keep_best = n > 0: after every block the frozen greedy policy is tried on n validation scenarios
    (their own random stream: learning goes on exactly as without them) and the table that did best
    (the later on a tie) is kept; the learner returned acts by it (``learner.kept``). ``learner``: go
    on with this one (made by an earlier call with the same arguments); ``after_block(learner)`` is
    called after every block.
    """
    check_range("train_behaviour", "iterations", iterations, 1, None, integer=True)
    check_range("train_behaviour", "every", every, 1, None, integer=True)
    check_range("train_behaviour", "keep_best", keep_best, 0, 100_000, integer=True)
    if learner is None:
        learner = BehaviourLearner(map, behaviour, perceive, learning, settings, seed=seed)
        learner.keep_best = keep_best
    while learner.iterations < iterations:
        learner.learn(min(every, iterations - learner.iterations), progress=progress)
        if keep_best:
            score = learner.success_rate(keep_best, seed=[0 if seed is None else seed, 17, learner.iterations])
            if learner.kept is None or score >= learner.kept["score"]:
                learner.kept = {"q": learner.q.copy(), "score": score, "iterations": learner.iterations}
        if after_block is not None:
            after_block(learner)
    learner.act_by_kept()
    return learner


def frame_vote(reads: Sequence):
    """The class of region the robot takes from several frames: the one read most often, a tie going
    to the latest read (the robot has come further in)."""
    if not len(reads):
        raise NavmemError("frame_vote needs at least one reading")
    reads = list(reads)
    return max(reversed(reads), key=reads.count)


REGION_LOOKS = ("facing_in", "past_border")
"""The ways CoordinatorSettings.region_look reads the class of region after a crossing."""


@dataclass(frozen=True)
class CoordinatorSettings:
    """The upper level (the paper gives none of these numbers)."""

    prior: float = 5.0
    """A priori knowledge: the upper Q-value the route's behaviour starts with (others start at 0)."""
    epsilon: float = 0.1
    """Exploration of the upper level while it learns (off in testing)."""
    gamma: float = 0.98
    """The upper level's discount per decision of the behaviour it ran (gamma^k over k decisions)."""
    reached: float = 10.0
    """Upper-level reward for reaching the target region."""
    closer: float = 1.0
    """Upper-level reward per region of route the activation gained (negative when it lost some)."""
    max_activations: int = 40
    """A navigation task fails after this many activations."""
    region_frames: int = 4
    """Decisions in a row, 1 to 100, that must find the robot in a neighbouring region before an
    activation counts it left (BehaviourSettings.region_frames; docs/guide/localisation.rst)."""
    region_look: str = "facing_in"
    """How the robot reads the class of region after crossing a border (REGION_LOOKS): "facing_in"
    squares up to face straight in (square_up) and reads one frame; "past_border" takes the vote
    (frame_vote) of the region_frames frames past the border, as the crossing behaviour drove them
    (after a go-away backed it across, neither: its views face out; PlaceBelief.reorient)."""
    observation_floor: float = 0.005
    """The least P(class of region seen | place) of the belief's observation model, in (0, 1): a
    misread never makes the true place impossible (observation_model)."""
    face_in: bool = True
    """At an unknown start, before its first look, the robot spins in place to face the nearest wall
    axis (square_up); False: it looks as it stands."""
    hand_over: float = math.radians(30)
    """[rad], 0 to pi. A crossing behaviour activated in a region the robot has just entered starts
    facing straight in (square_up) when the robot heads more than this off it; pi: never."""
    certain: float = 0.95
    """The belief counts the robot's place as certain once the most likely place holds this much."""
    seek: bool = True
    """While the belief is not certain, run the believed place's crossing behaviour whose exit is the
    information_move (Coordinator._seeking); False: always the route's behaviour of the most likely place."""
    compass: bool = False
    """True: the robot has a compass; its belief moves by the side it left by (N, E, S, W), an easier
    variant than the paper's robot, which knows only its exit relative to facing in (the default)."""
    memory: bool = True
    """False: a memoryless upper level, which acts on the class of region it saw last alone (its belief
    is uniform over the places of that class after every look), for the memory ablation."""

    def __post_init__(self):
        for name, high in (("prior", 1e6), ("epsilon", 1.0), ("gamma", 1.0), ("reached", 1e6), ("closer", 1e6)):
            check_range("CoordinatorSettings", name, getattr(self, name), 0.0, high)
        check_range("CoordinatorSettings", "max_activations", self.max_activations, 1, 100_000, integer=True)
        check_range("CoordinatorSettings", "region_frames", self.region_frames, 1, 100, integer=True)
        check_range("CoordinatorSettings", "observation_floor", self.observation_floor, 0.0, 1.0,
                     low_open=True, high_open=True)
        check_range("CoordinatorSettings", "certain", self.certain, 0.0, 1.0, low_open=True)
        check_choice("CoordinatorSettings", "region_look", self.region_look, REGION_LOOKS)
        check_range("CoordinatorSettings", "hand_over", self.hand_over, 0.0, math.pi)
        for name in ("face_in", "seek", "compass", "memory"):
            check_flag("CoordinatorSettings", name, getattr(self, name))


class Task(NamedTuple):
    """One navigation task, as recorded: from a region to a target."""

    start: str
    target: str
    known: bool
    """True when the coordinator was told the start region, False when it had to see it."""
    success: bool
    activations: int
    steps: int
    """Decisions x action_repeat: a lower bound on the physics steps (a decision may be held longer)."""
    contacts: int
    regions: int
    """Regions crossed (region changes on the way)."""
    route: tuple
    """The behaviours the coordinator activated, in order."""
    localised: int | None = None
    """Region crossings after which the belief was first certain (CoordinatorSettings.certain) and
    right; None if it never was. 0 for a known start."""
    stopped: bool = False
    """True when the robot stopped, believing it had arrived: success if it was right, else a false
    arrival; False: it ran out of activations (a time-out)."""
    restarts: int = 0
    """Times its belief collapsed (no place fitted what it did and saw) and started again from uniform."""


_EXIT_POINTS = {"straight": (1.0, 0.0), "left": (0.5, 0.5), "right": (0.5, -0.5), "back": (0.0, 0.0)}
_TURNS = {"straight": 0.0, "left": math.pi / 2, "right": -math.pi / 2, "back": math.pi}   # facing in, after


class Coordinator:
    """The upper level: picks a behaviour for the class of region, its entry side and the target;
    runs it until it ends; rewards it; and learns which to pick (an SMDP Q-table over
    (region, entry side, target) x behaviour), starting from the map's routes as a priori knowledge
    (from each place, the shortest route its behaviours can drive: route_length).

    ``learners`` maps behaviour names to BehaviourLearner (their tables are used, not changed).
    An activation that ends touching a wall (a time-out) is followed by the region's go-away
    behaviour (a corridor has none: cross corridor copes alone).
    """

    def __init__(self, map, learners: dict, perceive, settings: CoordinatorSettings | None = None,
                 learning: LearningSettings | None = None, seed=None, registry: BehaviourRegistry | None = None,
                 confusion=None):
        self.world = World(map, seed=seed)
        self.map, self.perceive = self.world.map, perceive
        self.registry = registry or behaviour_registry()
        """The behaviours it knows (by default the one registry): it needs a learner for each that applies."""
        self.learners = dict(learners)
        self.behaviours = [self.learners[n].behaviour for n in sorted(self.learners)]
        missing = {b.name for b in self.registry if scenarios(self.map, b)} - set(self.learners)
        if missing:
            raise NavmemError(f"the coordinator needs a learner for every behaviour that applies on map "
                              f"{self.map.name!r}; missing: " + ", ".join(sorted(missing)))
        self.settings = settings or CoordinatorSettings()
        self.learning = learning or LearningSettings()
        sizes = {n: lr.q.shape[0] for n, lr in self.learners.items() if "class_of_view" in lr.behaviour.inputs}
        wrong = [n for n, size in sizes.items() if size != perceive.n_views]
        if wrong:
            raise NavmemError(f"the perception gives {perceive.n_views} classes of view but the tables of "
                              + ", ".join(wrong) + f" have {sizes[wrong[0]]}")
        self.rng = np.random.default_rng(seed)
        n = len(self.map.regions)
        self.q = np.zeros((n, 4, n, len(self.behaviours)))          # (region, entry side, target, behaviour)
        self._hops = {r.label: self.map.hops(r.label) for r in self.map.regions}
        self._drives = self._drive_lengths()
        for reg in self.map.regions:
            for e, entry in enumerate("NESW"):
                if entry not in reg.openings:
                    continue
                for target in self.map.regions:
                    exit = self.route_exit(reg, target, entry)
                    for k, b in enumerate(self.behaviours):
                        if exit is not None and behaviour_fits(b, reg, entry, exit):
                            self.q[reg.index, e, target.index, k] = self.settings.prior
        self.tasks = []
        classes = classes_of_region(self.map)
        pim = getattr(perceive, "pim", None)
        seen_by_pim = pim is not None and getattr(perceive, "region", "truth") == "pim"
        if seen_by_pim and tuple(pim.classes) != classes:
            raise NavmemError(f"the image module tells the classes of region of map {pim.map.name!r}, not of "
                              f"map {self.map.name!r}")
        if confusion is None:
            confusion = pim.region_confusion() if seen_by_pim else np.eye(len(classes))
        elif np.shape(confusion) != (len(classes),) * 2:
            raise NavmemError(f"the confusion of the classes of region is {len(classes)} x {len(classes)} on map "
                              f"{self.map.name!r}, not {np.shape(confusion)}")
        self.observation = observation_model(confusion, [classes.index(class_of_region(self.map, lab, side))
                                                         for lab, side in places(self.map)],
                                             self.settings.observation_floor)
        """P(class of region seen | place), (classes, places): from ``confusion`` when given, else the
        Region Classifier's measured confusion (region="pim"), else a perfect one; floored."""
        self._classes = classes
        self.reads = []
        """(true class of region, class read) of every update of the belief, to be scored."""
        self.belief = PlaceBelief(self.map, self.observation, compass=self.settings.compass)
        """Its memory of where it is (PlaceBelief), as the last task left it."""
        self.odometry_offset = 0.0
        """[rad] The robot's own frame, turned from the world's: its odometry starts there. The upper
        level does not know it (only differences of odometry mean anything); a test may set any."""
        self._go_away = {kind: (k, b, None) for k, b in enumerate(self.behaviours) if b.exit == "away"
                         for kind in b.region_kinds}

    def _drive_lengths(self) -> dict:
        """{target label: {place: the fewest crossings that take a robot from that place (region, side
        entered by) into the target, each by a side some crossing behaviour leaves its place by}};
        a place from which none do is missing (docs/guide/localisation.rst)."""
        where = places(self.map)
        into = {p: [] for p in where}                   # place -> the places one drivable crossing before it
        for label, entry in where:
            for ahead in self._drive_moves(self.map.region(label), entry).values():
                into[ahead].append((label, entry))
        out = {}
        for target in self.map.regions:                 # breadth-first, backwards from the target's places
            d = {p: 0 for p in where if p[0] == target.label}
            frontier = list(d)
            while frontier:
                later = []
                for p in frontier:
                    for q in into[p]:
                        if q not in d:
                            d[q] = d[p] + 1
                            later.append(q)
                frontier = later
            out[target.label] = d
        return out

    def _drive_moves(self, region: Region, entry: str) -> dict:
        """{exit side: the place (region label, side entered by) it leads to} of every side some crossing
        behaviour leaves ``region`` by, entered by ``entry``."""
        fits = {exit for _, _, exit in self.choices(region, entry)}
        return {x: (self.map.neighbours(region)[x].label, OPPOSITE_SIDE[x]) for x in region.openings if x in fits}

    def route_exit(self, region: Region, target: Region, entry: str | None = None) -> str | None:
        """The side of ``region`` that a shortest route to ``target`` leaves by (None when there, or when
        no route leads there: a map may hold separate loops). Given the side ``entry`` it came in by,
        the shortest route the behaviours can drive (_drive_lengths: none leaves by its entry
        but a turn-back); else the shortest over the regions."""
        if region is target:
            return None
        if entry is not None:
            d, ahead = self._drives[target.label], self._drive_moves(region, entry)
            sides = [x for x in region.openings if x in ahead and ahead[x] in d]
            return min(sides, key=lambda x: d[ahead[x]]) if sides else None
        hops = self._hops[target.label]                 # only the regions from which the target can be reached
        sides = [side for side in region.openings if self.map.neighbours(region)[side].label in hops]
        return min(sides, key=lambda side: hops[self.map.neighbours(region)[side].label]) if sides else None

    def route_length(self, start, entry: str, target) -> int | None:
        """The fewest region crossings that drive a robot from ``start`` entered by side ``entry`` into
        ``target``, each by a side a crossing behaviour can leave by (see _drive_lengths): the
        shortest route this robot can take; None when it cannot get there."""
        start, target = self.map.region(start), self.map.region(target)
        if not (isinstance(entry, str) and len(entry) == 1 and entry in start.openings):
            raise NavmemError(f"region {start.label} cannot be entered by side {entry!r}; its sides are "
                              + ", ".join(start.openings))
        return self._drives[target.label].get((start.label, entry))

    def choices(self, region: Region, entry: str) -> list:
        """(index, behaviour, exit side) of every crossing behaviour that can run in ``region`` from ``entry``
        (a turn-back one leaves by ``entry`` itself)."""
        out = []
        for k, b in enumerate(self.behaviours):
            if b.exit == "away":
                continue
            for exit in region.openings:
                if behaviour_fits(b, region, entry, exit):
                    out.append((k, b, exit))
        return out

    def _state(self, region: Region, entry: str, target: Region) -> tuple:
        """The upper level's state: (class of region, entry side, target)."""
        return (region.index, "NESW".index(entry), target.index)

    def _pick(self, believed: Region, entry: str, target: Region, learn: bool, rng, arrived: bool = False) -> tuple:
        """(index, behaviour, exit) to activate: the go-away on a contact, else epsilon-greedy on the
        upper Q. Not on a contact the robot ``arrived`` with: the region's crossing behaviour handles
        that one (a go-away would back it into the region it came from)."""
        away = self._go_away.get(believed.kind)
        if self.world.class_of_contact != NO_CONTACT and away is not None and not arrived:
            return away
        options = self.choices(believed, entry)
        explore = learn and rng.random() < self.settings.epsilon
        if self.settings.seek and not explore and self.belief.most_likely()[2] < self.settings.certain:
            options = self._seeking(options, entry)
        values = [self.q[self._state(believed, entry, target)][k] for k, _, _ in options]
        return options[int(rng.integers(len(options))) if explore else greedy_action(values, rng)]

    def _seeking(self, options: list, entry: str) -> list:
        """The options whose move is the belief's information_move among the options' moves
        (settings.seek): each behaviour's exit relative to facing in (a side with the compass)."""
        move = (lambda exit: exit) if self.settings.compass else (lambda exit: relative_side(entry, exit))
        moves = list(dict.fromkeys(move(exit) for _, _, exit in options))
        if len(moves) < 2:
            return options
        best = self.belief.information_move(moves)
        return [o for o in options if move(o[2]) == best]

    def odometry(self) -> tuple:
        """(x, y, heading) in the robot's own frame: the world's pose turned by odometry_offset."""
        x, y, theta = self.world.pose
        c, s = math.cos(self.odometry_offset), math.sin(self.odometry_offset)
        return c * x - s * y, s * x + c * y, theta + self.odometry_offset

    def wall_axis(self, heading: float) -> float:
        """The wall axis nearest ``heading`` (in the robot's frame, as odometry gives it): the views tell
        how far the robot heads off the nearest wall axis, not which axis that is."""
        off = (self.world.pose.theta + math.pi / 4) % (math.pi / 2) - math.pi / 4
        axis = self.odometry()[2] - off
        return axis + round(wrap_angle(heading - axis) / (math.pi / 2)) * (math.pi / 2)

    def square_up(self, aim: float | None = None) -> int:
        """Spin the robot in place (spin_left, spin_right) until it heads ``aim`` (in its own frame, as
        odometry gives it; None: the nearest wall axis), within half a spin (3.5 degrees for the default
        robot, whose spin turns 6.9); returns the physics steps it took (settings.face_in, hand_over)."""
        if aim is not None and not (isinstance(aim, (int, float)) and math.isfinite(aim)):
            raise NavmemError(f"square_up: aim {aim!r} is not a heading in radians (or None: the nearest wall axis)")
        spin = abs(self.world.moves[ACTION_NAMES.index("spin_left")][1]) * self.world.robot.dt
        near = max(math.radians(3.5), spin / 2)
        aim = self.wall_axis(self.odometry()[2]) if aim is None else aim
        for k in range(max(40, math.ceil(math.pi / spin) + 2)):      # 13 spins make a quarter turn: 27 half a turn
            off = wrap_angle(aim - self.odometry()[2])
            if abs(off) <= near:
                return k
            self.world.step("spin_left" if off > 0 else "spin_right")
        return k + 1

    def exit_by(self, entered: tuple, facing_in: float, crossed: tuple) -> str:
        """The exit it left a place by, from odometry: it came in at ``entered`` (x, y, its own frame)
        facing ``facing_in`` and crossed out at ``crossed``, which is, in tiles, about 1 ahead (straight),
        half ahead and half to a side (left, right) or where it came in (back): the nearest of these."""
        c, s, size = math.cos(facing_in), math.sin(facing_in), self.map.settings.tile_size
        dx, dy = crossed[0] - entered[0], crossed[1] - entered[1]
        ahead, aside = (c * dx + s * dy) / size, (c * dy - s * dx) / size
        return min(_EXIT_POINTS, key=lambda x: (ahead - _EXIT_POINTS[x][0]) ** 2 + (aside - _EXIT_POINTS[x][1]) ** 2)

    def compass_side(self, facing_in: float, exit: str) -> str:
        """With the compass: the side ``exit`` leaves by for a robot facing ``facing_in`` (its own frame)."""
        heading = facing_in - self.odometry_offset
        return exit_side(OPPOSITE_SIDE[min("NESW", key=lambda x: abs(wrap_angle(heading - SIDE_HEADING[x])))], exit)

    def _look(self, sim: dict, frames: Sequence = ()) -> int:
        """The class of region seen (its index): the vote of ``frames`` (settings.region_look
        "past_border"), else the perception's reading now. ``sim`` (the simulator's true region and
        side entered by) reaches only the perception, which a ground-truth one needs, and self.reads."""
        reads = [z for z in frames if z is not None]
        z = frame_vote(reads) if reads else self.perceive.class_of_region(self.world, sim["entry"])
        if z not in self._classes:
            raise NavmemError(f"the perception saw a class of region {z!r} that map {self.map.name!r} has not")
        if sim["region"] is not None and sim["entry"] in sim["region"].openings:
            self.reads.append((class_of_region(self.map, sim["region"], sim["entry"]), z))
        return self._classes.index(z)

    def _localised(self, sim: dict) -> bool:                  # for the record: certain and right
        believed, side, p = self.belief.most_likely()
        return p >= self.settings.certain and believed is sim["region"] and side == sim["entry"]

    def navigate(self, start=None, target=None, known: bool = True, learn: bool = False, rng=None,
                 entry: str | None = None, watch=None) -> Task:
        """One task: from an entry pose of ``start`` coming in by side ``entry`` (each random by default)
        to ``target`` (random other). The paper's upper level, knowing only what the robot senses: look
        (the class of region), believe (update; predict by the exit odometry says it left by), choose (a
        behaviour of the most likely place; with settings.seek the information_move while not certain),
        act (run it, squared up first by settings.hand_over). It stops when the belief puts
        settings.certain on the target region; it succeeds if it is truly there. known: the belief starts
        certain at the start place, else uniform. A belief no place fits starts again (Task.restarts).
        learn: an SMDP update of the upper Q-table after every crossing behaviour, from the most likely
        place before to the one after, rewarded by what it believes. ``watch(world, moment)``: see
        run_activation."""
        rng = self.rng if rng is None else rng
        m, s, belief = self.map, self.settings, self.belief
        start = m.region(start) if start is not None else m.regions[rng.integers(len(m.regions))]
        targets = [r for r in m.regions if r is not start]
        target = m.region(target) if target is not None else targets[rng.integers(len(targets))]
        if entry is None:
            entry = start.openings[rng.integers(len(start.openings))]
        elif not (isinstance(entry, str) and len(entry) == 1 and entry in start.openings):
            raise NavmemError(f"region {start.label} has no opening on its {SIDE_NAMES.get(str(entry), repr(entry))} "
                              f"side; its openings are " + ", ".join(start.openings))
        self.world.reset(entry_pose(self.world, start, entry, rng))
        sim = {"region": start, "entry": entry}     # the simulator's: for its sensors, its behaviours and the record
        steps = contacts = changes = restarts = 0
        if known:
            belief.reset(start, entry)
        else:
            steps += self.square_up() if s.face_in else 0
            behind = self.compass_side(self.wall_axis(self.odometry()[2]), "back") if s.compass else None
            belief.reset(None, behind)                       # with a compass it knows the side behind it
            belief.update(self._look(sim))
        *entered, heading = self.odometry()                        # where it came in, in its own frame
        facing_in = self.wall_axis(heading)                          # and straight in
        localised = 0 if self._localised(sim) else None
        names, stopped, crossed = [], False, False
        hops = self._hops[target.label]
        for _ in range(s.max_activations):
            if belief.region_probability(target) >= s.certain:      # it believes it is there: it stops
                stopped = True
                break
            believed, believed_entry, _ = belief.most_likely()
            k, b, exit = self._pick(believed, believed_entry, target, learn, rng, crossed)
            learner = self.learners[b.name]
            if crossed and b.exit != "away" and abs(wrap_angle(self.odometry()[2] - facing_in)) > s.hand_over:
                steps += self.square_up(facing_in)       # hand over facing in, as the behaviours learned
            before, state = sim["region"], self._state(believed, believed_entry, target)
            # The behaviour runs where the robot truly is: the simulator's region and side only tell
            # run_activation when a border is crossed and name its outcome.
            run_exit = None if b.exit == "away" else next(
                (side for side in before.openings if relative_side(sim["entry"], side) == b.exit), None)
            crossings, frames, last = [], [], [before]

            def look(world, moment, crossings=crossings, frames=frames, last=last, away=b.exit == "away"):
                # the border-crossing event: where it happened, in the robot's own frame
                if world.region is not last[0] and world.region is not None:
                    crossings.append(self.odometry()[:2])
                    side = None if last[0] is None else m.side_towards(world.region, last[0])
                    sim.update(region=world.region,
                               entry=side or entry_behind(world.region, world.pose.theta, world.region.openings[0]))
                    last[0] = world.region
                if moment is None:
                    return
                if s.region_look == "past_border" and moment.ended and crossings and not away:
                    frames.append((len(crossings), self.perceive.class_of_region(world, sim["entry"])))
                if watch is not None:
                    watch(world, moment)

            act = run_activation(self.world, b, learner.q, self.perceive, before, sim["entry"], run_exit, rng,
                                 settings=dataclasses.replace(learner.settings, region_frames=s.region_frames),
                                 watch=look)
            names.append(b.name)
            steps += act.steps * learner.settings.action_repeat
            contacts += act.contacts
            look(self.world, None)                    # a crossing no step showed (a scripted activation)
            for point in crossings:                   # believe: predict by each move, in the robot's own frame
                moved = self.exit_by(entered, facing_in, point)
                try:
                    belief.predict(self.compass_side(facing_in, moved) if s.compass else moved) if s.memory \
                        else belief.reset()
                except NavmemError:                   # no place fits what it did: start again, and say so
                    belief.reset()
                    restarts += 1
                entered, facing_in = point, facing_in + _TURNS[moved]
            crossed = bool(crossings)
            changes += len(crossings)
            if crossed and b.exit == "away":          # backed across: the side it crossed is ahead of it
                side = belief.most_likely()[1]
                belief.reorient()                     # its views face out, which no look measured: no update
                facing_in += math.pi if belief.most_likely()[1] != side else 0.0
                sim["entry"] = entry_behind(sim["region"], self.world.pose.theta, sim["entry"])    # the same, truly
            elif crossed:                             # look: facing in, or the frames past the border
                past = [z for n, z in frames if n == len(crossings)][-s.region_frames:]
                if s.region_look == "facing_in":
                    steps += self.square_up(facing_in)
                    past = []
                belief.update(self._look(sim, past))      # floored: a misread never empties the belief
            if localised is None and self._localised(sim):
                localised = changes
            if learn and exit is not None:               # the upper level learns from crossing behaviours
                after, after_entry, _ = belief.most_likely()
                there = belief.region_probability(target) >= s.certain
                gain = hops[believed.label] - hops[after.label] if {believed.label, after.label} <= hops.keys() else 0
                reward = s.closer * gain + (s.reached if there else 0.0)      # believed: no route, no gain
                rewards = [0.0] * (act.steps - 1) + [reward]
                self.q[state][k] = smdp_update(self.q, state, k, rewards, self._state(after, after_entry, target),
                                               self.learning.alpha, s.gamma, terminal=there)
        task = Task(start.label, target.label, known, stopped and self.world.region is target, len(names), steps,
                    contacts, changes, tuple(names), localised, stopped, restarts)
        self.tasks.append(task)
        return task

    def __repr__(self):
        return (f"Coordinator(map {self.map.name!r}, {len(self.behaviours)} behaviours, "
                f"{len(self.tasks)} tasks, perception {self.perceive!r})")
