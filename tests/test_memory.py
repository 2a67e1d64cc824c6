"""6. Memory at the upper level: the belief over places (a discrete Bayes filter), checked against
a brute-force enumeration of every path, and its errors."""

import itertools
import math

import numpy as np
import pytest

import navmem

# A small alike map: a loop of four curves with a corridor on two sides, one palette.
SMALL = "┌─┐\n│.│\n└─┘\n\npalettes:\n* sand\n"


@pytest.fixture(scope="module")
def small():
    return navmem.parse_map(SMALL, name="small")


def enumerate_posterior(m, prior, moves, percepts, L):
    """The slow obvious filter: weight every path of places by its prior, its moves and its percepts.

    A path x0, x1, ..., xk is possible when each x_{t+1} lies across side moves[t] of x_t's region
    (entered by the opposite side) or, for a move None, equals x_t; its weight is
    prior(x0) * prod_t P(percepts[t] | x_{t+1}) (no percept after a None move). The posterior over
    the last place is the normalised sum of the weights of the paths ending there."""
    where = navmem.places(m)
    weight = dict.fromkeys(where, 0.0)
    for path in itertools.product(where, repeat=len(moves) + 1):
        w = prior[where.index(path[0])]
        for t, side in enumerate(moves):
            here, there = path[t], path[t + 1]
            if side is None:
                ok = there == here
            else:
                across = m.neighbours(here[0]).get(side)
                ok = across is not None and there == (across.label, {"N": "S", "S": "N", "E": "W", "W": "E"}[side])
            if not ok:
                w = 0.0
                break
            if side is not None:
                w *= L[percepts[t], where.index(there)]
        weight[path[-1]] += w
    total = sum(weight.values())
    return np.array([weight[x] / total for x in where])


def run_filter(m, prior, moves, percepts, L):
    b = prior
    for side, z in zip(moves, percepts):
        b = navmem.belief_predict(b, navmem.place_transition(m, side))
        if side is not None:
            b = navmem.belief_update(b, L[z])
    return b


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
    # a real walk of the robot: moves it can make from where it truly is, with percepts drawn from L
    here = where[rng.integers(len(where))]
    moves, percepts = [], []
    for _ in range(3):
        region = small.region(here[0])
        options = [s for s in region.openings if s != here[1]] + [None]
        side = options[rng.integers(len(options))]
        if side is not None:
            across = small.neighbours(region)[side]
            here = (across.label, {"N": "S", "S": "N", "E": "W", "W": "E"}[side])
        moves.append(side)
        p = L[:, where.index(here)]
        percepts.append(int(rng.choice(len(p), p=p / p.sum())))
    fast = run_filter(small, prior, moves, percepts, L)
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
    assert navmem.region_belief(small, both, "2") == pytest.approx(1.0) and both.max() == pytest.approx(0.5)


def test_the_transition_follows_the_region_graph(small):
    where = navmem.places(small)
    T = navmem.place_transition(small, "E")
    # region 1 (top left curve, open E and S) left by E: into region 2 by its W side
    assert T[where.index(("2", "W")), where.index(("1", "S"))] == 1.0
    # region 3 (top right curve, open S and W) has no E side: those places are ruled out
    assert T[:, where.index(("3", "W"))].sum() == 0.0
    assert np.array_equal(navmem.place_transition(small, None), np.eye(len(where)))


def test_a_move_back_out_of_a_dead_end_crosses_the_side_it_came_in_by():
    m = navmem.parse_map("[-]")                  # dead end 1 (open E), corridor 2, dead end 3 (open W)
    where = navmem.places(m)
    assert where == (("1", "E"), ("2", "E"), ("2", "W"), ("3", "W"))
    back = navmem.belief_predict(navmem.start_belief(m, "1", "E"), navmem.place_transition(m, "E"))
    assert back[where.index(("2", "W"))] == 1.0   # turned back through E: in the corridor, entered by its W side
    T = navmem.place_transition(m, "W")          # from the corridor entered by W, back the way it came (W)
    assert T[where.index(("1", "E")), where.index(("2", "W"))] == 1.0
    assert T[where.index(("1", "E")), where.index(("2", "E"))] == 1.0
    assert T[:, where.index(("1", "E"))].sum() == 0.0     # a dead end open E has no W side


def test_asking_about_a_region_the_map_lacks_is_a_clear_error(small):
    with pytest.raises(navmem.NavmemError, match="has no region '99'; its labels are 1, 2"):
        navmem.start_belief(small, "99")
    with pytest.raises(navmem.NavmemError, match="has no region '99'"):
        navmem.region_belief(small, navmem.start_belief(small), "99")
    with pytest.raises(navmem.NavmemError, match="cannot be entered by side 'N'"):
        navmem.start_belief(small, "1", "N")
    with pytest.raises(navmem.NavmemError, match="exit side is one of N, E, S, W"):
        navmem.place_transition(small, "up")


def test_a_percept_impossible_everywhere_is_a_clear_error_not_nan(small):
    b = navmem.start_belief(small, "1", "S")
    L = np.ones(len(b))
    L[navmem.places(small).index(("1", "S"))] = 0.0          # zero exactly where the robot may be
    with pytest.raises(navmem.NavmemError, match="probability 0 in every place"):
        navmem.belief_update(b, L)
    with pytest.raises(navmem.NavmemError, match="could have made that move"):
        navmem.belief_predict(navmem.start_belief(small, "3", "W"), navmem.place_transition(small, "E"))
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
    stay = navmem.place_transition(small, None)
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


def slow_expected_entropy(m, belief, side, L):
    """Every true place and every class it could show after the move, each path weighted: the entropy
    of the filter's belief after (side, z) by the enumeration, and H(belief) where the side is a wall."""
    where = navmem.places(m)
    stay, seen = 0.0, {}
    for x, p in zip(where, belief):
        across = m.neighbours(x[0]).get(side)
        if across is None:
            stay += p
            continue
        there = where.index((across.label, {"N": "S", "S": "N", "E": "W", "W": "E"}[side]))
        for z in range(len(L)):
            seen[z] = seen.get(z, 0.0) + p * L[z, there]
    out = stay * _entropy(belief)
    for z, pz in seen.items():
        if pz > 0:
            out += pz * _entropy(enumerate_posterior(m, belief, [side], [z], L))
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_expected_entropy_agrees_with_the_enumeration(small, seed):
    rng = np.random.default_rng(seed)
    L = noisy_model(small, rng)
    belief = rng.dirichlet(np.ones(len(navmem.places(small))) * 0.5)
    for side in "NESW":
        fast = navmem.expected_entropy(belief, navmem.place_transition(small, side), L)
        assert abs(fast - slow_expected_entropy(small, belief, side, L)) < 1e-9, side
    moves = {side: navmem.place_transition(small, side) for side in "NESW"}
    best = navmem.information_move(belief, moves, L)
    assert best == min("NESW", key=lambda side: slow_expected_entropy(small, belief, side, L))


def test_the_information_move_is_the_one_that_tells_the_places_apart():
    # places 0 and 1 are equally likely; move "a" leads them to places of one class (2, 3), move "b"
    # to places of two classes (4, 5): only "b" tells where the robot is.
    T = {s: np.zeros((6, 6)) for s in "ab"}
    T["a"][2, 0] = T["a"][3, 1] = 1.0
    T["b"][4, 0] = T["b"][5, 1] = 1.0
    L = navmem.observation_model(np.eye(2) * 50, [0, 0, 0, 0, 0, 1], floor=0.02)
    b = np.array([0.5, 0.5, 0, 0, 0, 0])
    assert navmem.belief_entropy(b) == pytest.approx(1.0)
    assert navmem.expected_entropy(b, T["a"], L) == pytest.approx(1.0)
    assert navmem.expected_entropy(b, T["b"], L) < 0.3
    assert navmem.information_move(b, T, L) == "b"
    assert navmem.information_move(b, {"a": T["a"], "c": T["a"]}, L) == "a"      # a tie: the first listed
    assert navmem.expected_entropy(b, np.zeros((6, 6)), L) == pytest.approx(1.0)   # a wall everywhere: no news
    with pytest.raises(navmem.NavmemError, match="at least one move"):
        navmem.information_move(b, {}, L)
