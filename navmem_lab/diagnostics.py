"""navmem_lab.diagnostics: looking inside the system.

aliasing() enumerates the situations of every behaviour's scenarios and tells which ones look
alike but need different actions: where a behaviour needs the turned-angle memory.
dyna_steps() groups a Dyna update trace by decision; view_class_map() and wall_distance() show
what the View Classifier's classes stand for. The upper level's exact yardstick, with perfect
percepts and without a compass (the paper's robot) unless asked: localisation_yardstick() (from
each start, the crossings until the place is certain, for a policy that knows the truth,
localisation_crossings(), and for the best that does not, worst case, map_minimum(), and
expected), arrival_yardstick() (the expected crossings until it stops, certain, at a target) and
indistinguishable() (the starts no percepts and moves can tell apart: they need a landmark);
upper_aliasing() gathers them without and with the compass. format_aliasing() and
format_upper_aliasing() write both levels as `navmem aliasing` prints them.

Moved names (issue 22): localisation_crossings, indistinguishable and upper_aliasing assumed a
compass and no turn-back; they take ``compass`` now (off by default) and allow every move a
crossing behaviour drives. "The map's minimum" is map_minimum, not localisation_crossings.

Uses from navmem.py: the sides of a tile, RELATIVE_EXITS, exit_side and class_of_region (1. Map),
World, cast_rays and the contact sensors (2, 3), the ProcessingImageModule (4), Update (5. Learning
core), the turned-angle classes, places and place_moves (6. Memory), the behaviour registry (7),
GroundTruthPerception, scenarios and behaviour_fits (8. Coordinator); from the lab: make_view_data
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
    RELATIVE_EXITS,
    SIDE_HEADING,
    GroundTruthPerception,
    Map,
    NavmemError,
    Region,
    Update,
    World,
    behaviour_fits,
    behaviour_registry,
    cast_rays,
    check_range,
    class_of_region,
    classes_of_region,
    exit_side,
    load_map,
    place_moves,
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


# -- The upper level: the exact yardstick ---------------------------------------
# A place is (region, side entered by). On entering one the robot sees its
# class of region (perfect percepts here), which tells the kind of region and
# which of left, straight on and right are open. Without a compass (the paper's
# robot) its moves are the relative exits left, straight, right and back (back:
# out by the side it came in by); with one (an easier variant) they are the
# sides N, E, S, W, and it knows the side it came in by from the start. A move
# is allowed where some crossing behaviour of the registry drives it: the
# turn-back at a dead end too, never a go-away.
#
# What the robot knows is a set S of places, those consistent with everything it
# saw: at an unknown start every place of the start's class of region (with the
# compass: entered by the start's side). A move m and the class c seen after it
# take S to {the place across m from y : y in S, m allowed at y, that place of
# class c}. No two places of S lead to one place (a region is entered by a side
# from one neighbour only), so a uniform prior over S stays uniform.
#
# The yardstick searches these sets exhaustively:
#   truth_aware  a policy that knows the true place and only has to make S a
#                single place: breadth first over (true place, S); a lower bound
#   worst        the best policy that does not (its move depends on S alone),
#                worst case over the true place: by levels, the sets certain at
#                once, then those with a move all of whose outcomes are in an
#                earlier level, ... until none is added (never: None)
#   expected     that policy's expected crossings under a uniform prior over S,
#                by value iteration over the graph of sets (it can have cycles),
#                from the worst case down
# and, for arrival, the same with "certain" read as "every place of S is in the
# target region".

class _Places(NamedTuple):
    """A map's places as the search needs them: by index."""

    where: tuple
    """The places (region label, side entered by), as navmem.places orders them."""
    classes: tuple
    """Class of region of each place."""
    moves: tuple
    """moves[k] = {move: index of the place it leads to}, the drivable moves of place k in move order."""
    starts: tuple
    """starts[k] = the set S of a robot that starts at place k not knowing where it is."""


def _places(m: Map, compass: bool) -> _Places:
    """The places of map m and their drivable moves, without or with the compass: navmem.place_moves
    (the map's geometry) where some crossing behaviour fits."""
    where = places(m)
    exits = tuple("NESW") if compass else RELATIVE_EXITS
    across = place_moves(m, exits)
    crossing = [b for b in behaviour_registry() if b.exit != "away"]
    classes = tuple(class_of_region(m, label, side) for label, side in where)
    moves = tuple({exit: int(across[k, j]) for j, exit in enumerate(exits) if across[k, j] >= 0
                   and any(behaviour_fits(b, m.region(label), entry, exit_side(entry, exit)) for b in crossing)}
                  for k, (label, entry) in enumerate(where))
    alike = {}
    for k, (_, side) in enumerate(where):
        alike.setdefault((classes[k], side if compass else None), []).append(k)
    starts = tuple(frozenset(alike[(classes[k], side if compass else None)]) for k, (_, side) in enumerate(where))
    return _Places(where, classes, moves, starts)


def drivable_moves(map="paper", compass: bool = False) -> dict:
    """{place: {move: the place it leads to}}: the moves some crossing behaviour can drive from each
    place (region, side entered by), the turn-back at a dead end included. Without the compass a
    move is a relative exit (navmem.RELATIVE_EXITS), with it a side N, E, S, W."""
    g = _places(map if isinstance(map, Map) else load_map(map), compass)
    return {x: {move: g.where[y] for move, y in g.moves[k].items()} for k, x in enumerate(g.where)}


def _after(g: _Places, S: frozenset, move, seen) -> frozenset:
    """The set S after ``move`` when the class of region ``seen`` is seen: the places across the move
    from a place of S where it is allowed, that show that class."""
    return frozenset(g.moves[y][move] for y in S if move in g.moves[y] and g.classes[g.moves[y][move]] == seen)


def _set_graph(g: _Places) -> dict:
    """{S: {move: ((share, S'), ...)}} over every set reachable from a start: the moves allowed at every
    place of S, and for each class of region it can show next, the share of S's places that show it and
    the set then."""
    graph, todo = {}, sorted(set(g.starts), key=sorted)
    while todo:
        S = todo.pop()
        if S in graph:
            continue
        ys = sorted(S)
        options = {}
        for move in g.moves[ys[0]]:
            if not all(move in g.moves[y] for y in ys):
                continue
            split = {}
            for y in ys:
                split.setdefault(g.classes[g.moves[y][move]], []).append(g.moves[y][move])
            options[move] = tuple((len(v) / len(S), frozenset(v)) for v in split.values())
            todo.extend(S2 for _, S2 in options[move] if S2 not in graph)
        graph[S] = options
    return graph


def _worst_case(graph: dict, stop) -> dict:
    """{S: the fewest crossings the best policy on S alone needs, whatever the true place, until stop(S)}
    for every set where that is finite (the others are left out): by levels."""
    worst = {S: 0 for S in graph if stop(S)}
    level = 0
    while True:
        level += 1
        new = [S for S, options in graph.items() if S not in worst
               and any(all(S2 in worst for _, S2 in outcomes) for outcomes in options.values())]
        if not new:
            return worst
        worst.update(dict.fromkeys(new, level))


def _expected(graph: dict, stop, worst: dict) -> tuple:
    """({S: the least expected crossings until stop, uniform prior over S}, {S: the move of the policy that
    takes them}) for every set of ``worst``: value iteration from the worst case (an upper bound) down,
    over the moves all of whose outcomes can stop."""
    value = {S: float(k) for S, k in worst.items()}
    usable = {S: [(move, outcomes) for move, outcomes in graph[S].items() if all(S2 in worst for _, S2 in outcomes)]
              for S in worst if not stop(S)}

    def cost(outcomes):
        return 1.0 + sum(share * value[S2] for share, S2 in outcomes)

    change = 1.0
    while change > 1e-12:
        change = 0.0
        for S, options in usable.items():
            best = min(cost(outcomes) for _, outcomes in options)
            change, value[S] = max(change, value[S] - best), best
    policy = {}
    for S, options in usable.items():              # the first move (in move order) that is as good as any
        policy[S] = next(move for move, outcomes in options if cost(outcomes) <= value[S] + 1e-9)
    return value, policy


def _follow(g: _Places, policy: dict, stop, x: int) -> int:
    """The crossings a policy on S alone takes from the true start x until stop."""
    S, crossings = g.starts[x], 0
    while not stop(S):
        move = policy[S]
        x = g.moves[x][move]
        S, crossings = _after(g, S, move, g.classes[x]), crossings + 1
    return crossings


def _truth_aware(g: _Places) -> list:
    """The fewest crossings to make S a single place, for a policy that knows the true place: breadth
    first over (true place, S), from each start; None where no moves ever do."""
    out = []
    for x in range(len(g.where)):
        frontier, depth, found = [(x, g.starts[x])], 0, None
        seen = set(frontier)
        while frontier:
            if any(len(S) == 1 for _, S in frontier):
                found = depth
                break
            nxt = []
            for y, S in frontier:
                for move, y2 in g.moves[y].items():
                    state = (y2, _after(g, S, move, g.classes[y2]))
                    if state not in seen:
                        seen.add(state)
                        nxt.append(state)
            frontier, depth = nxt, depth + 1
        out.append(found)
    return out


def localisation_crossings(map="paper", compass: bool = False) -> dict:
    """{place: the fewest region crossings after which a robot that starts there (entering it) and knows
    the truth can make the places consistent with what it saw a single one; None if no moves ever do}.

    A lower bound on any policy's crossings until certain (perfect percepts); without the compass by
    default, the paper's robot. See localisation_yardstick for the best policy that does not know the
    truth.
    """
    g = _places(map if isinstance(map, Map) else load_map(map), compass)
    return dict(zip(g.where, _truth_aware(g)))


def localisation_yardstick(map="paper", compass: bool = False) -> dict:
    """The crossings until the place is certain, from each start place, with perfect percepts: the
    exact figures of an exhaustive search over the sets of places consistent with what was seen.

    Returns a dict, each figure {place: value}: 'truth_aware' (localisation_crossings: a policy that
    knows the truth; a lower bound), 'worst' (the best policy that does not, its move a function of
    the set alone: the worst case over the true places of the start's set; map_minimum), 'expected'
    (the least expected crossings of such a policy, uniform over the start's set: the same for every
    place of that set), 'taken' (the crossings the policy with that least expectation takes from this
    true start); None where it can never be certain. Also 'map', 'compass', 'places', 'sets' (how many
    sets the search went through).
    """
    m = map if isinstance(map, Map) else load_map(map)
    g = _places(m, compass)
    graph = _set_graph(g)

    def certain(S):
        return len(S) == 1

    worst = _worst_case(graph, certain)
    value, policy = _expected(graph, certain, worst)
    fits = [g.starts[x] in worst for x in range(len(g.where))]
    return {"map": m.name, "compass": compass, "places": len(g.where), "sets": len(graph),
            "truth_aware": dict(zip(g.where, _truth_aware(g))),
            "worst": {x: worst.get(g.starts[k]) for k, x in enumerate(g.where)},
            "expected": {x: value.get(g.starts[k]) for k, x in enumerate(g.where)},
            "taken": {x: _follow(g, policy, certain, k) if fits[k] else None for k, x in enumerate(g.where)}}


def map_minimum(map="paper", compass: bool = False) -> dict:
    """The map's minimum: {place: the crossings the best policy that does not know the truth needs, in the
    worst case, until a robot that starts there not knowing where it is is certain of its place}
    (localisation_yardstick's 'worst'; None where it never can be). Perfect percepts, no compass by
    default."""
    return localisation_yardstick(map, compass)["worst"]


def arrival_yardstick(map="paper", compass: bool = False) -> dict:
    """The crossings until the robot stops, certain to be at the target, with perfect percepts: for every
    start place (not knowing it) and every other region as the target, the best policy that does not
    know the truth, stopping as soon as every place consistent with what it saw is in the target region.

    Returns a dict: 'expected' {(place, target label): the least expected crossings, uniform over the
    start's set; None where it can never be certain to be there}, 'taken' {(place, target label): the
    crossings that policy takes from this true start}, 'mean' (of 'expected' over the pairs where it is
    finite; None if none is), 'pairs' and 'reachable' (how many pairs there are, and finite), 'map',
    'compass'.
    """
    m = map if isinstance(map, Map) else load_map(map)
    g = _places(m, compass)
    graph = _set_graph(g)
    expected, taken = {}, {}
    for region in m.regions:
        target = region.label

        def there(S, target=target):
            return all(g.where[y][0] == target for y in S)

        worst = _worst_case(graph, there)
        value, policy = _expected(graph, there, worst)
        for k, x in enumerate(g.where):
            if x[0] != target:
                fits = g.starts[k] in worst
                expected[(x, target)] = value[g.starts[k]] if fits else None
                taken[(x, target)] = _follow(g, policy, there, k) if fits else None
    finite = [v for v in expected.values() if v is not None]
    return {"map": m.name, "compass": compass, "expected": expected, "taken": taken,
            "mean": float(np.mean(finite)) if finite else None, "pairs": len(expected), "reachable": len(finite)}


def indistinguishable(map="paper", compass: bool = False) -> dict:
    """{place: the other places of its start set that no sequence of percepts and moves from it ever tells
    it apart from}: a robot starting at the place can never be certain of it.

    The largest relation in which x and y differ, show the same class of region (and, with the compass,
    were entered by the same side), allow the same moves, and every move leads to two places that are
    again related."""
    m = map if isinstance(map, Map) else load_map(map)
    g = _places(m, compass)
    alike = {(x, y) for x in range(len(g.where)) for y in g.starts[x]
             if x != y and g.moves[x].keys() == g.moves[y].keys()}
    changed = True
    while changed:
        changed = False
        for x, y in sorted(alike):
            if any((g.moves[x][move], g.moves[y][move]) not in alike for move in g.moves[x]):
                alike.discard((x, y))
                changed = True
    return {p: [g.where[y] for y in sorted(g.starts[x]) if (x, y) in alike] for x, p in enumerate(g.where)}


def _spread(values) -> str:
    """'a to b, median c' of the finite values; 'never' if there are none."""
    known = [v for v in values if v is not None]
    if not known:
        return "never"
    if min(known) == max(known):
        return f"{min(known):g} from every start"
    return f"{min(known):g} to {max(known):g}, median {float(np.median(known)):g}"


def upper_aliasing(map="paper") -> dict:
    """The upper-level aliasing of a map, without and with the compass: 'yardstick' and 'arrival'
    ({False: ..., True: ...} of localisation_yardstick and arrival_yardstick), 'alike' (indistinguishable,
    without the compass: the places that have twins, with them), 'never' (the places that can never be
    certain without the compass), 'needs_landmark' (True when there are any), 'classes' (how many classes of
    region the map shows) and 'verdict', one line."""
    m = map if isinstance(map, Map) else load_map(map)
    yardstick = {c: localisation_yardstick(m, c) for c in (False, True)}
    arrival = {c: arrival_yardstick(m, c) for c in (False, True)}
    alike = {x: ys for x, ys in indistinguishable(m).items() if ys}
    worst = yardstick[False]["worst"]
    never = [x for x, k in worst.items() if k is None]
    n = len(worst)
    if len(never) == n:
        verdict = (f"map {m.name!r}: without the compass no start can ever be certain of its place: none of its {n} "
                   "places can be told apart from all the others by any percepts and moves (it needs a landmark)")
    else:
        verdict = (f"map {m.name!r}: without the compass the best policy is certain of its place after "
                   f"{_spread(worst.values())} crossings (worst case from each start)")
        if never:
            verdict += (f"; {len(never)} starts no percepts and moves can ever tell apart (they need a landmark): "
                        + ", ".join(f"{label}{side}" for label, side in never[:8]) + (" ..." if len(never) > 8 else ""))
    verdict += f"; with the compass after {_spread(yardstick[True]['worst'].values())}"
    return {"map": m.name, "places": n, "classes": len(classes_of_region(m)), "yardstick": yardstick,
            "arrival": arrival, "alike": alike, "never": never, "needs_landmark": bool(never), "verdict": verdict}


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
    """upper_aliasing()'s figures as `navmem aliasing --upper` prints them: the yardstick without and with
    the compass, the crossings from every start place (region + side entered by), the twins that need a
    landmark, and the verdict."""
    y, a = r["yardstick"], r["arrival"]

    def mean(values):
        known = [v for v in values if v is not None]
        return f"{np.mean(known):.2f}" if known else "never"

    def arrival(c):
        if a[c]["mean"] is None:
            return "never"
        return f"{a[c]['mean']:.2f}" + ("" if a[c]["reachable"] == a[c]["pairs"] else
                                        f" ({a[c]['reachable']} of {a[c]['pairs']} can)")

    rows = [("until certain of the place:", "", ""),
            ("  knowing the truth (a lower bound)", _spread(y[False]["truth_aware"].values()),
             _spread(y[True]["truth_aware"].values())),
            ("  the best policy not knowing it, worst case", _spread(y[False]["worst"].values()),
             _spread(y[True]["worst"].values())),
            ("  that policy on average, expected", mean(y[False]["expected"].values()),
             mean(y[True]["expected"].values())),
            ("until it stops, certain, at the target:", "", ""),
            (f"  the best policy, expected (mean of {a[False]['pairs']} pairs)", arrival(False), arrival(True))]
    lines = [f"map {r['map']}: {r['places']} places (region, side entered by), {r['classes']} classes of region; "
             "region crossings with perfect percepts",
             f"  {'':50s} {'without compass':>20s}  {'with compass':>20s}"]
    lines += [f"  {name:50s} {off:>20s}  {on:>20s}".rstrip() for name, off, on in rows]
    lines.append("  from each start, without the compass then with it: knowing the truth / the best policy's worst "
                 "case / what it takes ('-' never)")
    by_region = {}
    for x in y[False]["worst"]:
        cells = ["/".join("-" if y[c][f][x] is None else str(y[c][f][x]) for f in ("truth_aware", "worst", "taken"))
                 for c in (False, True)]
        by_region.setdefault(x[0], []).append(f"{x[1]} {cells[0]} {cells[1]}")
    lines += [f"  region {label:>4s}: " + ", ".join(cells) for label, cells in by_region.items()]
    told, groups = set(), []
    for x, twins in r["alike"].items():                 # each group of twins once
        if x not in told:
            told.update([x, *twins])
            groups.append(" = ".join(f"{label}{side}" for label, side in [x, *twins]))
    if groups:
        lines.append("  without the compass no percepts and moves ever tell these starts apart (each needs a "
                     "landmark): " + ", ".join(groups))
    return "\n".join(lines + [r["verdict"]])
