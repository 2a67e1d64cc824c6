"""navmem_lab.diagnostics: looking inside the system.

aliasing() enumerates the situations of every behaviour's scenarios and tells which ones look
alike but need different actions: where a behaviour needs the turned-angle memory.
dyna_steps() groups a Dyna update trace by decision; view_class_map() and wall_distance() show
what the View Classifier's classes stand for. upper_aliasing() does the same at the upper level:
from each place, how many region crossings until the place is certain with perfect percepts, and
which places no sequence of percepts and moves can tell apart (they need a landmark).
format_aliasing() and format_upper_aliasing() write both as `navmem aliasing` prints them.

Uses from navmem.py: World, cast_rays and the contact sensors (2, 3), GroundTruthPerception,
scenarios and the sides of a tile (8. Coordinator), the behaviour registry (7), the
ProcessingImageModule (4), the turned-angle classes (6. Memory), Update
(5. Learning core), places and class_of_region (1. Map, 6. Memory); from the lab: make_view_data
(training).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from navmem import (
    NO_CONTACT,
    OPPOSITE_SIDE,
    SIDE_HEADING,
    GroundTruthPerception,
    Map,
    NavmemError,
    Region,
    Update,
    World,
    behaviour_registry,
    cast_rays,
    check_range,
    class_of_region,
    load_map,
    places,
    scenarios,
)
from navmem_lab.training import TrainedPIM, check_trained, make_view_data


def wall_distance(map: Map, x, y, n_rays: int = 72) -> np.ndarray:
    """Distance [m] from each point (x, y) to the nearest wall, by n_rays rays all round."""
    x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
    a = np.linspace(-math.pi, math.pi, n_rays, endpoint=False)
    hit = cast_rays(map.grid, map.settings.cell_size, np.repeat(x, n_rays), np.repeat(y, n_rays),
                    np.tile(np.cos(a), len(x)), np.tile(np.sin(a), len(x)))
    return hit.distance.reshape(len(x), n_rays).min(axis=1)


def view_class_map(pim: TrainedPIM, region, n: int = 300, seed: int = 0) -> dict:
    """Classes of view over heading and wall distance in one region: n poses of any heading.

    Returns (n,) arrays heading [degrees, -180..180, 0 facing east],
    wall_distance [m] (to the nearest wall, all round) and view_class.
    """
    pim = check_trained(pim, "view_class_map")
    reg = pim.map.region(region)
    data = dataclasses.replace(pim.data, heading="uniform")
    views = make_view_data(pim.cameras, n, np.random.default_rng([seed, 5]), data, pim.view.settings.rows,
                           regions=[reg.label])
    return {"heading": np.degrees(views.poses[:, 2]), "wall_distance": wall_distance(pim.map, *views.poses[:, :2].T),
            "view_class": pim.view.predict(pim.profiles(views.strips))}


def dyna_steps(trace: Sequence[Update]) -> list:
    """A trace cut into Dyna steps: [(real Update, [its planning Updates]), ...]."""
    steps = []
    for u in trace:
        if u.kind == "real":
            steps.append((u, []))
        elif steps:
            steps[-1][1].append(u)
        else:
            raise NavmemError("a trace must begin with a real update, not a planning one")
    return steps


# -- Aliasing: which situations need memory ------------------------------------
# A behaviour perceives a state (class of view, class of contact); where one
# state stands for situations that need different actions, no policy that
# reacts to it alone can be right in all of them: it needs memory. aliasing()
# enumerates the situations of every scenario (region, entry, exit) of every
# behaviour: robot positions on a lattice over the region, headings every 10
# degrees that face along the way on (within 60 degrees of it), and the
# turned angle, the heading change since the behaviour began (the robot came
# in facing the entry's direction give or take 15 degrees). The way on is the
# path through the middle of the corridors, entry door -> centre -> exit door,
# 0.5 m ahead of the robot; an action is right there when it makes progress:
#
#   "ahead"          the way on is within 45 degrees of the heading
#   "left", "right"  it is at least 15 degrees off to that side
#
# (between 15 and 45 degrees, either will do). Situations are grouped by what
# the behaviour perceives (the class of view of GroundTruthPerception if the
# behaviour looks; the class of contact), and then by that and the class of
# turned angle. Go-away behaviours are left out: what they need, to get off
# the wall they feel, is in the contact itself.

AMBIGUOUS_SHARE = 0.1
"""A percept group is ambiguous when its best action is wrong for at least this share of its situations
(a few situations at the edge of an arc do not make a percept ambiguous)."""
MEMORY_GAIN = 0.05
"""A behaviour needs memory when its percepts alone make it wrong in at least AMBIGUOUS_SHARE of its
situations and the turned angle takes at least this share of all its situations off that."""


class AliasingRow(NamedTuple):
    """How aliased one behaviour's percepts are, without and with the turned angle."""

    behaviour: str
    kind: str
    inputs: tuple
    situations: int
    groups: int
    """Percept groups (class of view if it looks, class of contact) the situations fall in."""
    ambiguous: float
    """Share of situations in ambiguous groups (see AMBIGUOUS_SHARE)."""
    wrong: float
    """Share of situations where the group's best action is wrong: the least error of any policy
    that sees only the percept."""
    groups_memory: int
    ambiguous_memory: float
    wrong_memory: float


def percept_mixing(percepts, right) -> tuple:
    """How mixed the needs of situations grouped by percept are: (groups, ambiguous share, wrong share).

    percepts: (N, k) integers, one row a situation's percept; right: (N, A) booleans, the actions that
    are right in it. A group's best action is the one right in most of its situations; 'wrong' is the
    share of all situations where it is not; 'ambiguous' the share in groups where that is at least
    AMBIGUOUS_SHARE of the group.
    """
    right = np.asarray(right, bool)
    if len(right) == 0:
        return 0, 0.0, 0.0
    percepts = np.asarray(percepts, np.int64).reshape(len(right), -1)
    key = np.zeros(len(right), np.int64)
    for column in (percepts - percepts.min(axis=0)).T:           # one integer per percept: quicker to sort
        key = key * (int(column.max()) + 1) + column
    _, group = np.unique(key, return_inverse=True)
    group = group.ravel()
    n_groups = int(group.max()) + 1
    size = np.bincount(group, minlength=n_groups)
    served = np.stack([np.bincount(group, weights=right[:, a], minlength=n_groups) for a in range(right.shape[1])], 1)
    missed = size - served.max(axis=1)
    ambiguous = size[missed >= AMBIGUOUS_SHARE * size].sum()
    return n_groups, float(ambiguous / len(right)), float(missed.sum() / len(right))


def _turned_classes(angle, arcs: int) -> np.ndarray:
    """turned_angle_class of every angle [rad] of an array."""
    k = (np.mod(angle, 2 * math.pi) / (2 * math.pi) * arcs).astype(np.int64)
    return np.minimum(k, arcs - 1)


def _wrap_angles(a) -> np.ndarray:
    """Angles [rad] of an array wrapped into [-pi, pi), as wrap_angle does one."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi


def _contact_at(world: World, pose) -> int:
    """The class of contact of the robot put at ``pose``."""
    world.reset(pose)
    return world.class_of_contact


def _situations(world: World, region: Region, entry: str, exit: str, spacing: float = 0.1,
                heading_step: float = math.radians(10), entry_spread: float = math.radians(15),
                facing: float = math.radians(60)) -> tuple:
    """The situations of one scenario: (poses (N, 3), class of contact (N,), right actions (N, 3)), and the
    turned angles (N, 3): one column for each entry heading (-entry_spread, 0, +entry_spread)."""
    m = world.map
    doors = [m.door(region.label, m.neighbours(region)[side].label) for side in (entry, exit)]
    cx, cy = region.centre
    path = np.array([doors[0], region.centre, doors[1], (2 * doors[1][0] - cx, 2 * doors[1][1] - cy)])
    legs = np.diff(path, axis=0)
    length = np.hypot(legs[:, 0], legs[:, 1])
    start = np.concatenate([[0.0], np.cumsum(length)])
    half = m.settings.tile_size / 2
    grid = np.arange(-half + spacing / 2, half, spacing)
    points = [(cx + u, cy + v) for u in grid for v in grid if world.is_free(cx + u, cy + v)]
    headings = np.arange(-math.pi, math.pi, heading_step)
    reach = world.robot.radius + world.robot.contact_margin
    poses, contacts, right = [], [], []
    for x, y in points:
        rel = np.array([x, y]) - path[:-1]                              # nearest point of the path, 0.5 m on
        t = np.clip((rel * legs).sum(1) / length ** 2, 0, 1)
        gap = np.hypot(*(path[:-1] + t[:, None] * legs - (x, y)).T)
        k = int(np.argmin(gap))
        s = min(start[k] + t[k] * length[k] + 0.5, start[-1])
        j = min(int(np.searchsorted(start, s, side="right")) - 1, len(legs) - 1)
        tx, ty = path[j] + (s - start[j]) / length[j] * legs[j]
        err = _wrap_angles(math.atan2(ty - y, tx - x) - headings)
        on = np.abs(err) <= facing
        th, e = headings[on], err[on]
        poses.append(np.column_stack([np.full(len(th), x), np.full(len(th), y), th]))
        if world.is_clear(x, y, reach):                                  # touching nothing, whatever the heading
            contacts.append(np.full(len(th), NO_CONTACT))
        else:
            contacts.append([_contact_at(world, (x, y, h)) for h in th])
        right.append(np.column_stack([np.abs(e) <= math.pi / 4, e >= math.radians(15), e <= -math.radians(15)]))
    if not poses:
        return np.empty((0, 3)), np.empty(0, np.int64), np.empty((0, 3), bool), np.empty((0, 3))
    poses = np.concatenate(poses)
    came = SIDE_HEADING[OPPOSITE_SIDE[entry]] + np.array([-entry_spread, 0.0, entry_spread])
    turned = _wrap_angles(poses[:, 2:3] - came)
    return poses, np.concatenate(contacts).astype(np.int64), np.concatenate(right), turned


def aliasing(map="paper", arcs: int = 8, behaviours: Sequence[str] | None = None, spacing: float = 0.1,
             sweep=(1, 2, 4, 8, 16, 32), progress=None) -> dict:
    """Which situations need memory, on a map: percepts that stand for situations needing different actions.

    For every behaviour (but the go-aways) and each of its scenarios, the situations of the comment
    above (positions ``spacing`` [m] apart); grouped by what the behaviour perceives, then by that
    and the class of turned angle with ``arcs`` arcs. Returns a dict: 'rows' (an AliasingRow a
    behaviour); 'by_kind' and 'overall' ((groups, ambiguous, wrong) without and with memory);
    'sweep' ({kind or 'all': [(arcs, ambiguous, wrong), ...]} over ``sweep``); 'needs_memory'
    (behaviours wrong in at least AMBIGUOUS_SHARE of their situations without memory, and in
    MEMORY_GAIN less with it); 'verdict', one line.
    """
    check_range("aliasing", "arcs", arcs, 1, 360, integer=True)
    check_range("aliasing", "spacing", spacing, 0.02, 1.0)
    world = World(map, seed=0)
    m = world.map
    registry = behaviour_registry()
    chosen = [registry[name] for name in behaviours] if behaviours else [b for b in registry if b.exit != "away"]
    see = GroundTruthPerception(world.cameras.settings)
    say = progress or (lambda message: None)
    rows, pooled = [], {}
    for b in chosen:
        found = [s for s in scenarios(m, b) if s[2] is not None]
        if not found:
            continue
        parts = [_situations(world, reg, entry, exit, spacing) for reg, entry, exit in found]
        poses, contacts, right, turned = (np.concatenate([p[k] for p in parts]) for k in range(4))
        views = see.classes_of_view(m, poses) if b.at_sight else np.zeros(len(poses), np.int64)
        percept = np.repeat(np.stack([views, contacts], 1), 3, axis=0)     # one row per entry heading
        right, turned = np.repeat(right, 3, axis=0), turned.ravel()
        without = percept_mixing(percept, right)
        with_ = percept_mixing(np.column_stack([percept, _turned_classes(turned, arcs)]), right)
        kind = b.region_kinds[0]
        rows.append(AliasingRow(b.name, kind, b.inputs, len(right), *without, *with_))
        names = np.full(len(right), sorted(registry.behaviours).index(b.name))
        pool = pooled.setdefault(kind, [])
        pool.append((np.column_stack([names, percept]), right, turned))
        say(f"{b.name}: {len(right)} situations in {len(found)} scenarios; a policy without memory is wrong "
            f"in {100 * without[2]:.0f}% of them, with {arcs} arcs in {100 * with_[2]:.0f}%")
    if not rows:
        raise NavmemError(f"map {m.name!r}: no behaviour to diagnose (none of them applies here)")

    def mix(kinds, n_arcs):
        chunks = [c for kind in kinds for c in pooled[kind]]
        percept = np.concatenate([c[0] for c in chunks])
        turned = np.concatenate([c[2] for c in chunks])
        return percept_mixing(np.column_stack([percept, _turned_classes(turned, n_arcs)]),
                              np.concatenate([c[1] for c in chunks]))

    by_kind = {kind: (mix([kind], 1), mix([kind], arcs)) for kind in pooled}
    overall = (mix(pooled, 1), mix(pooled, arcs))
    curves = {kind: [(n, *mix([kind], n)[1:]) for n in sweep] for kind in pooled}
    curves["all"] = [(n, *mix(pooled, n)[1:]) for n in sweep]
    (_, amb, wrong), (_, amb_m, wrong_m) = overall
    needed = [r.behaviour for r in rows if r.wrong >= AMBIGUOUS_SHARE and r.wrong - r.wrong_memory >= MEMORY_GAIN]
    if wrong < AMBIGUOUS_SHARE or wrong - wrong_m < MEMORY_GAIN:
        verdict = (f"map {m.name!r}: no memory needed: a policy that sees only the percept is wrong in "
                   f"{100 * wrong:.0f}% of the situations ({100 * amb:.0f}% are in ambiguous percept groups), "
                   f"with {arcs} arcs of turned angle in {100 * wrong_m:.0f}%")
    else:
        verdict = (f"map {m.name!r}: memory needed: {100 * amb:.0f}% of the situations are in ambiguous percept "
                   f"groups, and a policy without memory is wrong in {100 * wrong:.0f}%; with {arcs} arcs of "
                   f"turned angle {100 * amb_m:.0f}% stay ambiguous, {100 * wrong_m:.0f}% wrong")
    return {"map": m.name, "arcs": arcs, "rows": rows, "by_kind": by_kind, "overall": overall, "sweep": curves,
            "needs_memory": needed, "verdict": verdict}


# -- The upper level: which starts can be told apart ----------------------------
# A place is (region, side entered by); the robot sees the class of region on
# entering (perfect percepts here) and knows which side it left by (a compass).
# It moves on through any open side but the one it came in by (no behaviour
# turns back); a place it may be in that has that side closed is ruled out, one
# that has it open moves across it (as the belief's place_transition does).


def _place_moves(m: Map):
    """(classes, moves, across): class of region of every place, the sides it can move on by, and
    across[x][side] = the place across that side (None where it is a wall)."""
    where = places(m)
    index = {x: k for k, x in enumerate(where)}
    classes = [class_of_region(m, label, side) for label, side in where]
    across = []
    for label, _ in where:
        nb = m.neighbours(label)
        across.append({s: (index[(nb[s].label, OPPOSITE_SIDE[s])] if s in nb else None) for s in "NESW"})
    moves = [[s for s in "NESW" if across[k][s] is not None and s != where[k][1]] for k in range(len(where))]
    return classes, moves, across


def indistinguishable(map="paper") -> dict:
    """{place: the other places that no sequence of percepts and moves from it ever tells it apart
    from}: a robot starting at the place can never be certain of it.

    The largest relation in which x and y differ, show the same class of region, and every move
    of x can be made from y too, leading to two places that again differ and are again related
    (two places that a move leads to the same place are told apart: after it the place is sure)."""
    m = map if isinstance(map, Map) else load_map(map)
    classes, moves, across = _place_moves(m)
    n = len(classes)
    alike = {(x, y) for x in range(n) for y in range(n) if x != y and classes[x] == classes[y]}
    changed = True
    while changed:
        changed = False
        for x, y in sorted(alike):
            if any(across[y][s] is None or (across[x][s], across[y][s]) not in alike for s in moves[x]):
                alike.discard((x, y))
                changed = True
    where = places(m)
    return {where[x]: [where[y] for y in range(n) if (x, y) in alike] for x in range(n)}


def localisation_crossings(map="paper") -> dict:
    """{place: the fewest region crossings after which a robot starting there (entering it) can be
    certain of its place, with perfect percepts and the best moves; None if it never can}.

    Breadth first over (true place, places it may still be in): start with the places of the
    start's class of region; every move keeps the places that can make it and see what is seen."""
    m = map if isinstance(map, Map) else load_map(map)
    classes, moves, across = _place_moves(m)
    out = {}
    for start, place in enumerate(places(m)):
        state = (start, frozenset(y for y in range(len(classes)) if classes[y] == classes[start]))
        frontier, seen, depth, found = [state], {state}, 0, None
        while frontier and found is None:
            if any(len(S) == 1 for _, S in frontier):
                found = depth
                break
            nxt = []
            for x, S in frontier:
                for s in moves[x]:
                    x2 = across[x][s]
                    S2 = frozenset(across[y][s] for y in S if across[y][s] is not None
                                   and classes[across[y][s]] == classes[x2])
                    if (x2, S2) not in seen:
                        seen.add((x2, S2))
                        nxt.append((x2, S2))
            frontier, depth = nxt, depth + 1
        out[place] = found
    return out


def upper_aliasing(map="paper") -> dict:
    """The upper-level aliasing of a map: 'crossings' (localisation_crossings), 'alike'
    (indistinguishable: the places that have twins, with them), 'never' (places that can never be
    certain), 'needs_landmark' (True when there are any) and 'verdict', one line."""
    m = map if isinstance(map, Map) else load_map(map)
    crossings = localisation_crossings(m)
    alike = {x: ys for x, ys in indistinguishable(m).items() if ys}
    never = [x for x, k in crossings.items() if k is None]
    known = [k for k in crossings.values() if k is not None]
    verdict = (f"map {m.name!r}: {len(crossings)} places (region, side entered by); "
               + (f"certain after {min(known)} to {max(known)} crossings (median {float(np.median(known)):g})"
                  if known else "none can ever be certain"))
    if never:
        verdict += (f"; {len(never)} places no percepts and moves can ever tell apart (needs a landmark): "
                    + ", ".join(f"{label}{side}" for label, side in never[:8]) + (" ..." if len(never) > 8 else ""))
    return {"map": m.name, "crossings": crossings, "alike": alike, "never": never, "needs_landmark": bool(never),
            "verdict": verdict}


def format_aliasing(r: dict) -> str:
    """aliasing()'s figures as `navmem aliasing` prints them: a row a behaviour, without memory and
    with its arcs of turned angle, then the behaviours that need memory and the verdict."""
    memory = f"with {r['arcs']} arcs"
    lines = [f"{'behaviour':30s} {'percept':9s} {'situations':>10s}  {'without memory':>17s}  {memory:>17s}",
             f"{'':30s} {'':9s} {'':>10s}  {'ambiguous':>9s} {'wrong':>7s}  {'ambiguous':>9s} {'wrong':>7s}"]
    for row in r["rows"]:
        way = "at sight" if "class_of_view" in row.inputs else "blind"
        lines.append(f"{row.behaviour:30s} {way:9s} {row.situations:10d}  {100 * row.ambiguous:8.1f}% "
                     f"{100 * row.wrong:6.1f}%  {100 * row.ambiguous_memory:8.1f}% {100 * row.wrong_memory:6.1f}%")
    lines.append(f"(ambiguous: situations in percept groups where the group's best action is wrong in at least "
                 f"{100 * AMBIGUOUS_SHARE:.0f}% of the group; wrong: situations, in any group, where a "
                 "policy that sees only the percept must act wrongly, so wrong can exceed ambiguous)")
    if r["needs_memory"]:
        lines.append("memory needed by: " + ", ".join(r["needs_memory"]))
    return "\n".join(lines + [r["verdict"]])


def format_upper_aliasing(r: dict) -> str:
    """upper_aliasing()'s figures as `navmem aliasing --upper` prints them: the crossings from every start
    place (region + side entered by), the starts that need a landmark, and the verdict."""
    lines = [f"map {r['map']}: region crossings until the place is certain, from each start (region + side "
             f"entered by; '-' never: needs a landmark)"]
    by_region = {}
    for (label, side), k in r["crossings"].items():
        by_region.setdefault(label, []).append(f"{side} {'-' if k is None else k}")
    lines += [f"  region {label:>4s}: " + ", ".join(cells) for label, cells in by_region.items()]
    lines += [f"  start {label}{side} cannot be told apart from " + ", ".join(f"{a}{b}" for a, b in twins)
              + ": needs a landmark" for (label, side), twins in r["alike"].items()]
    return "\n".join(lines + [r["verdict"]])
