"""6. Memory at the upper level: the belief over places (a discrete Bayes filter) that moves by the
exit relative to facing in (the paper's robot has no compass), checked against a brute-force
enumeration of every path, a hand-built table, the compass transition turned, a map turned by quarter
turns, and its errors."""

import itertools
import math

import numpy as np
import pytest
from helpers import dense_transition, rotate_map, turned_side

import navmem

# A small alike map: a loop of four curves with a corridor on two sides, one palette.
SMALL = "┌─┐\n│.│\n└─┘\n\npalettes:\n* sand\n"


@pytest.fixture(scope="module")
def small():
    return navmem.parse_map(SMALL, name="small")


OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E"}
# Travelling north (entered by S): left is W, right is E, back is S; each quarter turn clockwise moves them on.
BY_HAND = {"straight": 0, "right": 1, "back": 2, "left": 3}


def side_of(entry, exit):
    """The side a robot that came in by ``entry`` leaves by going ``exit``, by quarter turns from ahead."""
    return exit if exit in OPPOSITE else turned_side(OPPOSITE[entry], BY_HAND[exit])


def enumerate_posterior(m, prior, moves, percepts, L):
    """The slow obvious filter: weight every path of places by its prior, its moves and its percepts.

    A path x0, x1, ..., xk is possible when each x_{t+1} lies across the side that moves[t] leaves
    x_t by (a relative exit from x_t's side entered by, or a side), entered by the opposite side, or,
    for a move None, equals x_t; its weight is prior(x0) * prod_t P(percepts[t] | x_{t+1}) (no
    percept after a None move). The posterior over the last place is the normalised sum of the
    weights of the paths ending there."""
    where = navmem.places(m)
    weight = dict.fromkeys(where, 0.0)
    for path in itertools.product(where, repeat=len(moves) + 1):
        w = prior[where.index(path[0])]
        for t, move in enumerate(moves):
            here, there = path[t], path[t + 1]
            side = None if move is None else side_of(here[1], move)
            if side is None:
                ok = there == here
            else:
                across = m.neighbours(here[0]).get(side)
                ok = across is not None and there == (across.label, {"N": "S", "S": "N", "E": "W", "W": "E"}[side])
            if not ok:
                w = 0.0
                break
            if move is not None:
                w *= L[percepts[t], where.index(there)]
        weight[path[-1]] += w
    total = sum(weight.values())
    return np.array([weight[x] / total for x in where])


def run_filter(m, prior, moves, percepts, L, compass=False):
    """The belief object's steps, and beside them the dense formula b = T @ b (dense_transition)."""
    belief, b = navmem.PlaceBelief(m, L, compass=compass), prior
    belief.p = prior
    for move, z in zip(moves, percepts):
        if move is not None:
            belief.predict(move)
        b = navmem.belief_predict(b, dense_transition(m, move))
        if move is not None:
            belief.update(z)
            b = navmem.belief_update(b, L[z])
    assert np.allclose(belief.p, b, atol=1e-12, rtol=0)
    return belief.p


def noisy_model(m, rng):
    classes = navmem.classes_of_region(m)
    where = navmem.places(m)
    confusion = rng.integers(0, 20, size=(len(classes), len(classes))) + 30 * np.eye(len(classes), dtype=int)
    return navmem.observation_model(confusion, [classes.index(navmem.class_of_region(m, *x)) for x in where], 0.02)


@pytest.mark.parametrize("seed", range(12))
def test_the_filter_agrees_with_the_enumeration_of_paths(small, seed):
    rng = np.random.default_rng(seed)
    L = noisy_model(small, rng)
    where = navmem.places(small)
    prior = rng.dirichlet(np.ones(len(where)))
    compass = seed % 3 == 2                            # a third of the walks with the compass variant
    # a real walk of the robot: moves it can make from where it truly is, with percepts drawn from L
    here = where[rng.integers(len(where))]
    moves, percepts = [], []
    for _ in range(3):
        region = small.region(here[0])
        options = [s for s in region.openings if s != here[1]] + [None]
        side = options[rng.integers(len(options))]
        if side is not None:
            across = small.neighbours(region)[side]
            move = side if compass else navmem.relative_side(here[1], side)
            here = (across.label, OPPOSITE[side])
        moves.append(None if side is None else move)
        p = L[:, where.index(here)]
        percepts.append(int(rng.choice(len(p), p=p / p.sum())))
    fast = run_filter(small, prior, moves, percepts, L, compass)
    slow = enumerate_posterior(small, prior, moves, percepts, L)
    assert np.allclose(fast, slow, atol=1e-12, rtol=0)
    assert abs(fast.sum() - 1) < 1e-12


def test_a_known_start_is_certain_and_an_unknown_one_uniform(small):
    where = navmem.places(small)
    b = navmem.start_belief(small, "2", "W")
    assert b[where.index(("2", "W"))] == 1.0 and b.sum() == 1.0
    u = navmem.start_belief(small)
    assert np.allclose(u, 1 / len(where)) and len(where) == 16
    both = navmem.start_belief(small, "2")
    belief = navmem.PlaceBelief(small, np.ones((1, len(where))))
    belief.p = both
    assert belief.region_probability("2") == pytest.approx(1.0) and both.max() == pytest.approx(0.5)
    assert belief.region_probability(small.region("1")) == 0.0


def test_the_transition_follows_the_region_graph(small):
    where = navmem.places(small)
    T = dense_transition(small, "E")
    # region 1 (top left curve, open E and S) left by E: into region 2 by its W side
    assert T[where.index(("2", "W")), where.index(("1", "S"))] == 1.0
    # region 3 (top right curve, open S and W) has no E side: those places are ruled out
    assert T[:, where.index(("3", "W"))].sum() == 0.0
    assert np.array_equal(dense_transition(small, None), np.eye(len(where)))


def test_the_relative_transition_against_a_table_built_by_hand(small):
    # The loop 1 2 3 / 4 . 5 / 6 7 8 of four curves and four corridors. Entered by its S side, curve 1
    # (open E, S) turns right into 2 (entered by W); entered by E it turns left into 4 (entered by N).
    by_hand = {("1", "S"): {"right": ("2", "W")}, ("1", "E"): {"left": ("4", "N")},
               ("2", "W"): {"straight": ("3", "W")}, ("2", "E"): {"straight": ("1", "E")},
               ("3", "W"): {"right": ("5", "N")}, ("3", "S"): {"left": ("2", "E")},
               ("4", "N"): {"straight": ("6", "N")}, ("4", "S"): {"straight": ("1", "S")},
               ("5", "N"): {"straight": ("8", "N")}, ("5", "S"): {"straight": ("3", "S")},
               ("6", "N"): {"left": ("7", "W")}, ("6", "E"): {"right": ("4", "S")},
               ("7", "W"): {"straight": ("8", "W")}, ("7", "E"): {"straight": ("6", "E")},
               ("8", "N"): {"right": ("7", "E")}, ("8", "W"): {"left": ("5", "S")}}
    where = navmem.places(small)
    assert set(by_hand) == set(where)
    moves = navmem.place_moves(small)
    for i, place in enumerate(where):
        for k, exit in enumerate(navmem.RELATIVE_EXITS):
            want = by_hand[place].get(exit)
            if exit == "back":                               # back out the way it came: the side it entered by
                across = small.neighbours(place[0])[place[1]]
                want = (across.label, OPPOSITE[place[1]])
            assert moves[i, k] == (-1 if want is None else where.index(want)), (place, exit)
            T = dense_transition(small, exit)         # the dense matrix: the same move
            assert T[:, i].sum() == (want is not None) and (want is None or T[where.index(want), i] == 1.0)


@pytest.mark.parametrize("name", ["paper", "maze"])
def test_the_relative_transition_is_the_compass_one_turned_to_each_place(name):
    m = navmem.load_map(name)
    where = navmem.places(m)
    compass = {side: dense_transition(m, side) for side in "NESW"}
    for exit in navmem.RELATIVE_EXITS:
        T = dense_transition(m, exit)
        for i, (_, entry) in enumerate(where):       # column i is the compass move by that place's own side
            assert np.array_equal(T[:, i], compass[side_of(entry, exit)][:, i]), (where[i], exit)
    moves = navmem.place_moves(m, tuple("NESW"))
    for k, side in enumerate("NESW"):
        dense = np.full(len(where), -1)
        rows, cols = np.nonzero(compass[side])
        dense[cols] = rows
        assert np.array_equal(moves[:, k], dense)


@pytest.mark.parametrize("quarters", [1, 2, 3])
def test_the_same_looks_and_exits_give_beliefs_that_turn_with_the_map(quarters):
    """The paper's regions are alike "except for a translation or a rotation": on the paper map turned by
    quarter turns, the same looks and relative exits give the same beliefs, place for turned place, and
    the same information moves; a compass belief does not (it is told the side)."""
    m, turned = navmem.load_map("paper"), rotate_map(navmem.load_map("paper"), quarters)
    where, there = navmem.places(m), navmem.places(turned)
    order = [there.index((label, turned_side(side, quarters))) for label, side in where]
    classes = navmem.classes_of_region(m)
    assert navmem.classes_of_region(turned) == classes
    L = {mm: navmem.observation_model(np.eye(len(classes)), [classes.index(navmem.class_of_region(mm, *x))
                                                              for x in navmem.places(mm)]) for mm in (m, turned)}
    a, b = navmem.PlaceBelief(m, L[m]), navmem.PlaceBelief(turned, L[turned])
    rng = np.random.default_rng(quarters)
    here = where[rng.integers(len(where))]
    z = classes.index(navmem.class_of_region(m, *here))
    a.update(z)
    b.update(z)
    for _ in range(8):                                  # a walk of the robot, told as looks and relative exits
        assert np.allclose(b.p[order], a.p, atol=1e-12, rtol=0)
        exits = [x for x in navmem.RELATIVE_EXITS if navmem.exit_side(here[1], x) in m.region(here[0]).openings
                 and x != "back"]
        assert a.information_move(exits) == b.information_move(exits)
        exit = exits[rng.integers(len(exits))]
        side = navmem.exit_side(here[1], exit)
        here = (m.neighbours(here[0])[side].label, OPPOSITE[side])
        z = classes.index(navmem.class_of_region(m, *here))
        a.predict(exit), b.predict(exit)
        a.update(z), b.update(z)
    assert np.allclose(b.p[order], a.p, atol=1e-12, rtol=0)
    c, d = navmem.PlaceBelief(m, L[m], compass=True), navmem.PlaceBelief(turned, L[turned], compass=True)
    c.predict("N"), d.predict("N")
    assert not np.allclose(d.p[order], c.p)


def test_a_move_back_out_of_a_dead_end_crosses_the_side_it_came_in_by():
    m = navmem.parse_map("[-]")                  # dead end 1 (open E), corridor 2, dead end 3 (open W)
    where = navmem.places(m)
    assert where == (("1", "E"), ("2", "E"), ("2", "W"), ("3", "W"))
    back = navmem.belief_predict(navmem.start_belief(m, "1", "E"), dense_transition(m, "E"))
    assert back[where.index(("2", "W"))] == 1.0   # turned back through E: in the corridor, entered by its W side
    T = dense_transition(m, "W")          # from the corridor entered by W, back the way it came (W)
    assert T[where.index(("1", "E")), where.index(("2", "W"))] == 1.0
    assert T[where.index(("1", "E")), where.index(("2", "E"))] == 1.0
    assert T[:, where.index(("1", "E"))].sum() == 0.0     # a dead end open E has no W side


def test_asking_about_a_region_the_map_lacks_is_a_clear_error(small):
    with pytest.raises(navmem.NavmemError, match="has no region '99'; its labels are 1, 2"):
        navmem.start_belief(small, "99")
    with pytest.raises(navmem.NavmemError, match="has no region '99'"):
        navmem.PlaceBelief(small, np.ones((1, 16))).region_probability("99")
    with pytest.raises(navmem.NavmemError, match="cannot be entered by side 'N'"):
        navmem.start_belief(small, "1", "N")
    with pytest.raises(navmem.NavmemError, match="an exit is one of left, straight, right, back"):
        navmem.place_moves(small, ("up",))
    belief = navmem.PlaceBelief(small, np.ones((1, 16)))
    with pytest.raises(navmem.NavmemError, match="moves by left, straight, right, back, not by 'N'"):
        belief.predict("N")
    with pytest.raises(navmem.NavmemError, match=r"observation model is \(classes of region, 16 places\)"):
        navmem.PlaceBelief(small, np.ones((2, 3)))


def test_a_percept_impossible_everywhere_is_a_clear_error_not_nan(small):
    b = navmem.start_belief(small, "1", "S")
    L = np.ones(len(b))
    L[navmem.places(small).index(("1", "S"))] = 0.0          # zero exactly where the robot may be
    with pytest.raises(navmem.NavmemError, match="probability 0 in every place"):
        navmem.belief_update(b, L)
    with pytest.raises(navmem.NavmemError, match="could have made that move"):
        navmem.belief_predict(navmem.start_belief(small, "3", "W"), dense_transition(small, "E"))
    with pytest.raises(navmem.NavmemError, match="could have made that move"):      # a curve has no straight on
        navmem.belief_move(navmem.start_belief(small, "3", "W"), navmem.place_moves(small)[:, 1])
    with pytest.raises(navmem.NavmemError, match="one a place"):
        navmem.belief_update(b, np.ones(3))


def test_a_misread_never_makes_the_true_place_impossible(small):
    """From a spread belief, a run of misreads leaves the true place a share (the floor's), and
    reading right wins it back: both equal to the closed form b ~ L[wrong]^5 * L[right]^n."""
    classes = navmem.classes_of_region(small)
    where = navmem.places(small)
    place_class = np.array([classes.index(navmem.class_of_region(small, *x)) for x in where])
    true = where.index(("2", "W"))
    wrong = next(z for z in range(len(classes)) if z != place_class[true])
    stay = dense_transition(small, None)
    shares = {}
    for floor in (0.02, 1e-12):
        L = navmem.observation_model(np.eye(len(classes)) * 100, place_class, floor=floor)   # a confident reader
        b = navmem.start_belief(small)                             # unknown: uniform over the places
        assert b[true] < 0.5
        for _ in range(5):                                         # five misreads in a row, staying put
            b = navmem.belief_update(navmem.belief_predict(b, stay), L[wrong])
            assert b[true] > 0 and np.isfinite(b).all()
        closed = L[wrong] ** 5 / (L[wrong] ** 5).sum()
        assert np.allclose(b, closed, rtol=1e-9, atol=0)
        shares[floor] = b[true]
        for _ in range(20):
            b = navmem.belief_update(b, L[place_class[true]])
        closed = L[wrong] ** 5 * L[place_class[true]] ** 20
        assert np.allclose(b, closed / closed.sum(), rtol=1e-9, atol=0)
        if floor == 0.02:
            assert b[place_class == place_class[true]].sum() > 0.9    # back on the places of its class
    assert shares[0.02] > 1e-10 and shares[1e-12] < 1e-50, shares      # the floor is what keeps it possible
    with pytest.raises(navmem.NavmemError, match="floor"):
        navmem.observation_model(np.eye(len(classes)), place_class, floor=0.0)


def test_the_observation_model_is_the_floored_row_normalised_confusion():
    C = np.array([[8, 2, 0], [0, 0, 0], [1, 1, 8]])
    L = navmem.observation_model(C, [0, 1, 2, 0], floor=0.05)
    assert L.shape == (3, 4)
    row0 = np.array([0.8, 0.2, 0.05]) / 1.05                   # floored, then normalised again
    assert np.allclose(L[:, 0], row0) and np.allclose(L[:, 3], row0)
    assert np.allclose(L[:, 1], 1 / 3)                         # a class never tested: uniform
    assert np.allclose(L.sum(axis=0), 1.0)


def _entropy(p):
    return -sum(q * math.log2(q) for q in p if q > 0)


def slow_expected_entropy(m, belief, move, L):
    """Every true place and every class it could show after the move, each path weighted: the entropy
    of the filter's belief after (move, z) by the enumeration, and H(belief) where the side is a wall."""
    where = navmem.places(m)
    stay, seen = 0.0, {}
    for x, p in zip(where, belief):
        side = side_of(x[1], move)
        across = m.neighbours(x[0]).get(side)
        if across is None:
            stay += p
            continue
        there = where.index((across.label, OPPOSITE[side]))
        for z in range(len(L)):
            seen[z] = seen.get(z, 0.0) + p * L[z, there]
    out = stay * _entropy(belief)
    for z, pz in seen.items():
        if pz > 0:
            out += pz * _entropy(enumerate_posterior(m, belief, [move], [z], L))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_expected_entropy_agrees_with_the_enumeration(small, seed):
    rng = np.random.default_rng(seed)
    L = noisy_model(small, rng)
    belief = rng.dirichlet(np.ones(len(navmem.places(small))) * 0.5)
    for exits in (navmem.RELATIVE_EXITS, tuple("NESW")):
        table = navmem.place_moves(small, exits)
        for k, move in enumerate(exits):
            fast = navmem.expected_entropy(belief, table[:, k], L)
            assert abs(fast - slow_expected_entropy(small, belief, move, L)) < 1e-9, move
        best = navmem.information_move(belief, {move: table[:, k] for k, move in enumerate(exits)}, L)
        assert best == min(exits, key=lambda move: slow_expected_entropy(small, belief, move, L))


def test_the_information_move_is_the_one_that_tells_the_places_apart():
    # places 0 and 1 are equally likely; move "a" leads them to places of one class (2, 3), move "b"
    # to places of two classes (4, 5): only "b" tells where the robot is.
    T = {"a": np.array([2, 3, -1, -1, -1, -1]), "b": np.array([4, 5, -1, -1, -1, -1])}   # place_moves columns
    L = navmem.observation_model(np.eye(2) * 50, [0, 0, 0, 0, 0, 1], floor=0.02)
    b = np.array([0.5, 0.5, 0, 0, 0, 0])
    assert navmem.belief_entropy(b) == pytest.approx(1.0)
    assert navmem.expected_entropy(b, T["a"], L) == pytest.approx(1.0)
    assert navmem.expected_entropy(b, T["b"], L) < 0.3
    assert navmem.information_move(b, T, L) == "b"
    assert navmem.information_move(b, {"a": T["a"], "c": T["a"]}, L) == "a"      # a tie: the first listed
    assert navmem.expected_entropy(b, np.full(6, -1), L) == pytest.approx(1.0)   # a wall everywhere: no news
    with pytest.raises(navmem.NavmemError, match="at least one move"):
        navmem.information_move(b, {}, L)
