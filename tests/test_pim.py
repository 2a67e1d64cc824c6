"""The Processing Image Module: LVQ rules by hand, fast paths against slow references, the module.
The module most tests use is the ``pim`` fixture (conftest.py); its training views are tests/lab's."""

import warnings

import numpy as np
import pytest
from helpers import SMALL_PIM, overlapping_classes, two_codebooks

import navmem
import navmem_lab


def close(a, b):
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


# -- the window and the rules, by hand -----------------------------------------
# w = 0.3: s = 0.7/1.3 = 0.538

def test_window_uses_plain_distances():
    assert navmem.in_window(0.9, 1.1, 0.3) and navmem.in_window(1.1, 0.9, 0.3)   # 0.818, symmetric
    assert not navmem.in_window(0.2, 1.8, 0.3)                                     # 0.111
    assert navmem.in_window(1.0, 1.6, 0.3)              # plain: 0.625 > 0.538 ...
    assert not navmem.in_window(1.0, 1.6 ** 2, 0.3)     # ... squared it would be 0.39: outside
    assert not navmem.in_window(0.0, 1.0, 0.3)          # on one prototype
    assert navmem.in_window(0.0, 0.0, 0.3)              # on both: no ZeroDivisionError


M2, L2 = np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([0, 1])


def test_lvq1_pulls_a_right_winner_and_pushes_a_wrong_one():
    before = M2.copy()
    close(navmem.lvq1_update(M2, L2, np.array([0.5, 0.0]), 0, 0.1), [[0.05, 0], [2, 0]])
    close(navmem.lvq1_update(M2, L2, np.array([0.5, 0.0]), 1, 0.1), [[-0.05, 0], [2, 0]])
    close(M2, before)                                   # the input is never changed



# Three prototypes on a line: 0 (class 0) at 0, 1 (class 1) at 2, 2 (class 1) at 10.
M3, L3 = np.array([[0.0], [2.0], [10.0]]), np.array([0, 1, 1])


def test_lvq2_moves_both_when_everything_holds():
    # x = 0.9 of class 1: nearest 0 (wrong, d 0.9), next 1 (right, d 1.1), ratio 0.818
    close(navmem.lvq2_update(M3, L3, np.array([0.9]), 1, 0.1), [[-0.09], [1.89], [10.0]])


@pytest.mark.parametrize("x, y, why", [
    (0.9, 0, "nearest right"),
    (0.2, 1, "outside the window (0.2/1.8)"),
    (0.0, 1, "x on the wrong prototype"),
    (6.5, 0, "nearest and next-nearest both wrong"),
])
def test_lvq2_moves_nothing_unless_all_hold(x, y, why):
    close(navmem.lvq2_update(M3, L3, np.array([x]), y, 0.1), M3)


def test_next_nearest_is_a_prototype_not_a_class():
    # two class-0 prototypes at 0 and 1, class 1 at 3: for x = 0.8 of class 1 the next-nearest
    # is the other class-0 prototype, so LVQ2 must not move (a per-class version would)
    m, labels = np.array([[0.0], [1.0], [3.0]]), np.array([0, 0, 1])
    close(navmem.lvq2_update(m, labels, np.array([0.8]), 1, 0.1), m)



def test_schedules():
    assert navmem.linear_rate(0.3, 0, 100) == 0.3 and navmem.linear_rate(0.3, 50, 100) == 0.15
    with pytest.raises(navmem.NavmemError, match="schedule = 'cosine' is not one of 'linear'"):
        navmem.train_codebooks(np.zeros((1, 2, 1)), np.array([0, 1]), np.zeros((1, 2, 1)), np.array([[0, 1]]),
                               "lvq2", 1, 0.1, np.random.default_rng(0), schedule="cosine")


# -- initialisation and the vectorised trainer against the pure rules ----------

def slow_knn_correct(X, y, k):
    out = []
    for n in range(len(X)):
        d = [np.linalg.norm(X[n] - X[q]) if q != n else np.inf for q in range(len(X))]
        near = np.argsort(d, kind="stable")[:k]
        votes = {c: int(np.sum(y[near] == c)) for c in np.unique(y)}
        own = votes.pop(y[n])
        out.append(own > max(votes.values()))
    return np.array(out)


def test_knn_correct_by_hand_and_against_the_slow_version():
    X = np.array([0, 1, 2, 3, 4, 5, 12.5, 10, 11, 12, 13, 14, 15], float)[:, None]   # 12.5: class 0 among 1s
    y = np.array([0] * 7 + [1] * 6)
    assert navmem.knn_correct(X, y, 3).tolist() == [True] * 6 + [False] + [True] * 6
    rng = np.random.default_rng(0)
    X2 = rng.integers(0, 4, size=(80, 2)).astype(float)          # many ties in distance
    y2 = (X2[:, 0] + rng.integers(0, 2, 80) > 2).astype(int)
    np.testing.assert_array_equal(navmem.knn_correct(X2, y2, 5), slow_knn_correct(X2, y2, 5))
    m, labels = navmem.init_class_balanced(X, y, 3, np.random.default_rng(0), k=3)
    assert labels.tolist() == [0, 0, 0, 1, 1, 1] and 12.5 not in m[:3, 0]
    with pytest.raises(navmem.NavmemError, match="class 1 has 6"):
        navmem.init_class_balanced(X, y, 7, np.random.default_rng(0))
    with pytest.raises(navmem.NavmemError, match="Generator"):
        navmem.init_class_balanced(X, y, 1, 0)


@pytest.mark.parametrize("rule", ["lvq1", "lvq2"])
def test_train_codebooks_equals_the_pure_rules_step_for_step(rule):
    Z, y, m0, labels, steps, train = two_codebooks()
    fast = train(rule)
    for b in range(2):
        m = m0[b]
        for t, n in enumerate(steps):
            a = navmem.linear_rate(0.1, t, 80)
            if rule == "lvq1":
                m = navmem.lvq1_update(m, labels[b], Z[b, n], y[n], a)
            else:
                m = navmem.lvq2_update(m, labels[b], Z[b, n], y[n], a)
        np.testing.assert_allclose(fast[b], m, atol=1e-12)


def test_the_default_placement_learns_overlapping_classes():
    X, y = overlapping_classes()
    net = navmem.LVQNetwork.fit(X, y, 2, np.random.default_rng(1))
    assert np.abs(net.codebook).max() < 2 * np.abs((X - net.mean) / net.scale).max()
    assert np.mean(net.predict(X) == y) > 0.3                         # chance is 1/18
    assert net.grid == (18, 2) and "18x2 grid" in repr(net)
    k = net.winner(X[:5])
    close(net.winner_coords(X[:5]), np.stack([k // 2, k % 2], axis=1))
    d = net.distances(X[:5])
    close(net.class_distances(X[:5]), np.minimum(d[:, 0::2], d[:, 1::2]))


def test_vq_update_is_the_running_mean_of_what_a_unit_wins():
    m, counts = navmem.vq_update([[0.0], [10.0]], [0, 0], np.array([2.0]))
    close(m, [[2.0], [10.0]])
    m, counts = navmem.vq_update(m, counts, np.array([4.0]))
    close(m, [[3.0], [10.0]])
    assert counts.tolist() == [2, 0]
    rng = np.random.default_rng(0)
    centres = np.array([[0, 0], [5, 0], [0, 5.0]])
    X = np.concatenate([c + rng.normal(0, 0.3, (50, 2)) for c in centres])
    vq = navmem.KohonenVQ.fit(X, 3, np.random.default_rng(1))
    found = vq.codebook * vq.scale + vq.mean
    assert max(np.linalg.norm(found - c, axis=1).min() for c in centres) < 0.2
    assert sorted(vq.counts.tolist()) == [50, 50, 50]


# -- stereo ----------------------------------------------------------------------

def slow_column_disparity(L, R, max_d, block):
    """Per column, the plain loops of column_disparities's formula (integer disparity)."""
    w, r = L.shape[1], block // 2
    out = []
    for x in range(w):
        costs = []
        for d in range(max_d + 1):
            cols = [c for c in range(max(x - r, 0), min(x + r + 1, w)) if c >= d]
            costs.append(np.inf if x < d else np.mean([np.abs(L[:, c] - R[:, c - d]).sum() for c in cols]))
        out.append(int(np.argmin(costs)))
    return np.array(out)


def loop_costs(strips, max_d, block):
    """The cost volume C[n, d, x] one disparity at a time, with running sums (navmem's first version)."""
    L, R = strips[:, 0].astype(np.float32), strips[:, 1].astype(np.float32)
    n, w = L.shape[0], L.shape[2]
    D, r = max_d + 1, block // 2
    x1, x2 = np.clip(np.arange(w) - r, 0, w), np.clip(np.arange(w) + r + 1, 0, w)
    cost = np.full((n, D, w), np.inf, np.float32)
    for d in range(D):
        col = np.zeros((n, w + 1), np.float32)
        np.cumsum(np.abs(L[:, :, d:] - R[:, :, :w - d]).sum(axis=1), axis=1, out=col[:, d + 1:])
        lo = np.maximum(x1, d)
        cost[:, d, d:] = ((col[:, x2] - col[:, lo]) / np.maximum(x2 - lo, 1))[:, d:]
    return cost


def test_column_disparities_match_the_loop_over_disparities_on_camera_strips():
    cams = navmem.StereoCameras(navmem.load_map("paper"))
    views = navmem_lab.make_view_data(cams, 1, np.random.default_rng(3))
    cost = loop_costs(views.strips, 30, 7)
    d0 = np.argmin(cost, axis=1)
    np.testing.assert_array_equal(navmem.column_disparities(views.strips, 30, 7, subpixel=False), d0)
    sub = navmem.column_disparities(views.strips, 30, 7)
    assert np.all(np.abs(sub - d0) <= 0.5) and np.any(sub != d0)


def subpixel_from_costs(cost):
    """The parabola's vertex through d - 1, d, d + 1 of a cost volume (N, D, W), as the docstring says."""
    D = cost.shape[1]
    d0 = np.argmin(cost, axis=1)
    take = lambda k: np.take_along_axis(cost, np.clip(k, 0, D - 1)[:, None], axis=1)[:, 0]
    cm, c0, cp = take(d0 - 1), take(d0), take(d0 + 1)
    with np.errstate(invalid="ignore"):
        curve = cm - 2 * c0 + cp
        ok = (d0 > 0) & (d0 < D - 1) & np.isfinite(cm) & np.isfinite(cp) & (curve > 0)
        offset = np.where(ok, 0.5 * (cm - cp) / np.where(ok, curve, 1), 0.0)
    return d0 + np.clip(offset, -0.5, 0.5)


@pytest.mark.parametrize("n, rows, w, max_d, block", [(70, 16, 100, 30, 7), (3, 5, 40, 12, 3), (2, 300, 33, 32, 9)])
def test_column_disparities_in_small_integers_are_the_float_cost_volumes_to_the_bit(n, rows, w, max_d, block):
    """The batched matcher (8/16-bit column sums, running sums in 32 bits, batches of 64) against the
    cost volume built one disparity at a time in float32: the same disparities, subpixel included."""
    rng = np.random.default_rng(n)
    tex = rng.integers(0, 256, (n, 1, rows, w + 8)).astype(np.uint8)
    noisy = np.clip(tex[..., 3:3 + w] + rng.normal(0, 10, (n, 1, rows, w)), 0, 255).astype(np.uint8)
    strips = np.concatenate([tex[..., :w], noisy], axis=1)                   # the right strip 3 px on
    want = subpixel_from_costs(loop_costs(strips, max_d, block))
    got = navmem.column_disparities(strips, max_d, block)
    np.testing.assert_array_equal(got, want)
    assert got.flags.c_contiguous          # in C order: a mean over it adds in the same order as before
    mirrored = strips[:, ::-1, :, ::-1]                                   # a view, as distance_profiles passes
    np.testing.assert_array_equal(navmem.column_disparities(mirrored, max_d, block),
                                  subpixel_from_costs(loop_costs(np.ascontiguousarray(mirrored), max_d, block)))
    as_float = strips.astype(float) + 0.25                                 # not grey levels: the float path
    np.testing.assert_array_equal(navmem.column_disparities(as_float, max_d, block),
                                  subpixel_from_costs(loop_costs(as_float, max_d, block)))


def test_distance_profiles_are_those_of_the_float_cost_volumes_to_the_bit():
    """distance_profiles (its left-edge pass on only the columns it keeps) against the profiles made
    from the reference cost volumes of the whole strips and of the whole mirrored edge."""
    cams = navmem.StereoCameras(navmem.load_map("paper"))
    views = navmem_lab.make_view_data(cams, 4, np.random.default_rng(5))
    s = navmem.ViewSettings()
    D, c = s.max_disparity, s.max_disparity // 3
    for strips in (views.strips, views.strips[:5]):            # a batch, and a few (every disparity at once)
        disparity = subpixel_from_costs(loop_costs(strips, D, s.block))
        edge = c + D + s.block
        mirrored = np.ascontiguousarray(strips[:, ::-1, :, edge - 1::-1])
        disparity[:, :c] = subpixel_from_costs(loop_costs(mirrored, D, s.block))[:, ::-1][:, :c]
        depth = navmem.depth_from_disparity(disparity, cams.settings.focal_px, cams.settings.baseline, s.max_range)
        got = navmem.distance_profiles(strips, cams.settings.focal_px, cams.settings.baseline, s)
        want = navmem._band_medians(depth, s.n_bands)
        np.testing.assert_array_equal(got, want)
        assert got.strides == want.strides and (np.log(got).mean(axis=0) == np.log(want).mean(axis=0)).all()



def test_band_medians_are_each_bands_median_by_hand_and_to_the_bit():
    """_band_medians (two np.median calls: the wider bands, then the narrower) against np.median of
    every band of np.array_split on its own, on random widths and band counts (more bands than
    columns too), with ties, inf and NaN; and a case by hand."""
    np.testing.assert_array_equal(navmem._band_medians(np.arange(1.0, 11.0)[None], 3), [[2.5, 6.0, 9.0]])
    rng = np.random.default_rng(4)
    for k in range(400):
        n, w, bands = int(rng.integers(1, 5)), int(rng.integers(1, 120)), int(rng.integers(1, 14))
        values = rng.exponential(2.0, (n, w)).round(k % 3)
        values[rng.random((n, w)) < 0.05 * (k % 4)] = [np.inf, np.nan][k % 2]
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)            # the median of an empty band
            want = np.stack([np.median(b, axis=1) for b in np.array_split(values, bands, axis=1)], axis=1)
            np.testing.assert_array_equal(navmem._band_medians(values, bands), want)


def test_column_disparities_against_the_slow_version_and_a_known_shift():
    rng = np.random.default_rng(1)
    L = rng.integers(0, 255, (4, 50)).astype(float)
    R = np.roll(L, -6, axis=1) + rng.normal(0, 8, (4, 50))
    strips = np.clip(np.stack([L, R])[None], 0, 255).astype(np.uint8)
    got = navmem.column_disparities(strips, 12, 5, subpixel=False)[0]
    np.testing.assert_array_equal(got, slow_column_disparity(*strips[0].astype(float), 12, 5))
    tex = rng.integers(0, 255, (1, 1, 20, 140)).astype(np.uint8)
    strips = np.concatenate([tex[..., 20:120], tex[..., 32:132]], axis=1)           # right = left moved 12 px
    np.testing.assert_allclose(navmem.column_disparities(strips, 30)[0, 30:], 12, atol=0.05)


def test_depth_from_disparity():
    close(navmem.depth_from_disparity([10.0, 2.0, 0.0, -1.0], 100.0, 0.1, max_range=4.0), [1.0, 4.0, 4.0, 4.0])


# -- the module ------------------------------------------------------------------


def test_stereo_profile_is_close_to_the_renderer_depth(pim):
    cams = pim.cameras
    views = navmem_lab.make_view_data(cams, 6, np.random.default_rng(1))
    truth = navmem.true_profiles(views.depth, pim.view.settings)
    err = np.abs(pim.profiles(views.strips) - truth) / truth
    assert np.median(err) < 0.12                # 9.5% on 360 views (ViewSettings.rows): 90 degrees, f = 50 px
    assert np.median(err[:, 0]) < 0.35          # the left edge, matched from the right image (125% if not)


def test_classify_one_pair_and_a_batch_alike(pim):
    world = navmem.World(pim.map, seed=0)
    views = [world.see()] + [pim.cameras.render(world.random_pose()) for _ in range(3)]
    region, view = pim.classify(np.stack([v.left for v in views]), np.stack([v.right for v in views]))
    assert region.shape == view.shape == (4,) and (0 <= view).all() and (view < 5).all()
    assert pim.classify(views[0].left, views[0].right) == (region[0], view[0])
    assert all(pim.classify(v.left, v.right) == (region[k], view[k]) for k, v in enumerate(views))
    many = [pim.cameras.render(world.random_pose()) for _ in range(150)]           # more than a batch of 128
    regions, kinds = pim.classify(np.stack([v.left for v in many]), np.stack([v.right for v in many]))
    assert [pim.classify(v.left, v.right) for v in many] == list(zip(regions, kinds))
    assert pim.classify_view(views[0])[0] == pim.classes[region[0]]
    assert pim.classes == navmem.classes_of_region(pim.map)   # not labels: alike regions
    with pytest.raises(navmem.NavmemError, match=r"\(N, 100, 100, 3\)"):
        pim.classify(views[0].left[:50], views[0].right[:50])
    assert "TrainedPIM(map 'paper', seed 3, 240 entry views of 7 classes of region" in repr(pim)  # 6 a place


def test_the_paper_s_layer2_input_works_too(pim):
    train = navmem_lab.make_view_data(pim.cameras, 12, np.random.default_rng(2), SMALL_PIM["data"])
    rc = navmem.RegionClassifier.fit(train.images, train.region, np.random.default_rng(0),
                                     navmem.dataclasses.replace(SMALL_PIM["region"], layer2_input="coords"))
    assert rc.layer2.codebook.shape[1] == 12                       # six winners' (row, col)
    assert rc.predict(train.images[:3]).shape == (3,)


# -- the model file ---------------------------------------------------------------


def test_settings_are_checked_by_name():
    with pytest.raises(navmem.NavmemError, match="RegionSettings.layer2_input = 'winners'.*'coords'"):
        navmem.RegionSettings(layer2_input="winners")
    with pytest.raises(navmem.NavmemError, match="ViewSettings.block = 4 must be odd"):
        navmem.ViewSettings(block=4)
