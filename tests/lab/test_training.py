"""The lab's training views and train_pim: labelled, reproducible, spoiled by noise, inside their
regions; a TrainedPIM measures its own confusion of the classes of region, and navmem's module
takes one given."""
import dataclasses
import math

import numpy as np
import pytest

import navmem
import navmem_lab
from navmem import NavmemError


def test_border_distance_by_hand():
    m = navmem.load_map("paper")                       # tiles of 1.8 m
    poses = [(0.9, 0.9, 0.0), (0.9, 0.9, math.pi / 2), (1.0, 0.5, math.pi), (0.9, 0.9, math.pi / 4)]
    np.testing.assert_allclose(navmem_lab.border_distance(m, poses), [0.9, 0.9, 1.0, 0.9 * math.sqrt(2)],
                               rtol=0, atol=1e-12)


def test_views_are_labelled_reproducible_and_noisy(pim):
    cams = pim.cameras
    a = navmem_lab.make_view_data(cams, 2, np.random.default_rng(0))
    b = navmem_lab.make_view_data(cams, 2, np.random.default_rng(0))
    np.testing.assert_array_equal(a.images, b.images)
    assert a.images.shape == (36, 2, 10, 10, 3) and a.strips.shape == (36, 2, 16, 100)
    assert [cams.map.region_at(x, y).index for x, y, _ in a.poses] == a.region.tolist()
    clean = navmem_lab.make_view_data(cams, 2, np.random.default_rng(0), navmem_lab.PIMDataSettings(noise=False))
    np.testing.assert_array_equal(clean.poses, a.poses)
    assert not np.array_equal(clean.images, a.images)
    for reg, (_, _, th) in zip(a.region, a.poses):    # travel headings face an opening, within 4 sd
        side = min(cams.map.regions[reg].openings, key=lambda s: abs(navmem.wrap_angle(navmem.SIDE_HEADING[s] - th)))
        assert abs(navmem.wrap_angle(navmem.SIDE_HEADING[side] - th)) < math.radians(60)


def test_views_at_given_poses_are_those_poses_rendered_labelled_and_spoiled(pim):
    cams = pim.cameras
    entry = navmem_lab.make_entry_views(cams, 1, np.random.default_rng(3))
    at = navmem_lab.make_views_at(cams, entry.poses, entry.region, entry.place_class, np.random.default_rng(4))
    np.testing.assert_array_equal(at.poses, entry.poses)
    np.testing.assert_array_equal(at.region, entry.region)
    np.testing.assert_array_equal(at.place_class, entry.place_class)
    clean = navmem_lab.make_views_at(cams, entry.poses[:2], entry.region[:2], entry.place_class[:2],
                                     np.random.default_rng(4), navmem_lab.PIMDataSettings(noise=False))
    np.testing.assert_array_equal(clean.images[0], cams.reduce(np.stack([cams.render(entry.poses[0]).left,
                                                                       cams.render(entry.poses[0]).right])[None])[0])
    assert not np.array_equal(clean.images, at.images[:2])
    with pytest.raises(navmem.NavmemError, match="one of each a view"):
        navmem_lab.make_views_at(cams, entry.poses, entry.region[:-1], entry.place_class, np.random.default_rng(0))


def test_the_settings_of_the_views_are_checked_by_name():
    with pytest.raises(NavmemError, match="PIMDataSettings.heading = 'north'"):
        navmem_lab.PIMDataSettings(heading="north")
    with pytest.raises(NavmemError, match="PIMDataSettings.per_region"):
        navmem_lab.PIMDataSettings(per_region=0)


def test_views_keep_the_robot_inside_its_region_by_the_margin():
    cams = navmem.StereoCameras(navmem.load_map("loop"))
    ts = cams.map.settings.tile_size
    for margin in (0.0, 0.15, 0.5):
        data = navmem_lab.PIMDataSettings(margin=margin, noise=False)
        views = navmem_lab.make_view_data(cams, 30, np.random.default_rng(0), data)
        inside = np.minimum(views.poses[:, :2] % ts, ts - views.poses[:, :2] % ts).min(axis=1)
        assert inside.min() >= margin
        if margin == 0.0:
            assert inside.min() < 0.15                          # without it, bodies cross borders
    with pytest.raises(navmem.NavmemError, match="margin"):
        navmem_lab.PIMDataSettings(margin=-0.1)


def test_stereo_rows_must_hold_the_horizon():
    with pytest.raises(navmem.NavmemError, match=r"do not hold the cameras' horizon \(row 50.0\)"):
        navmem_lab.train_pim("loop", view=navmem.ViewSettings(rows=(7, 20)))


def test_a_trained_module_measures_its_confusion_on_validation_entry_views(pim):
    data = dataclasses.replace(pim.data, val_per_region=3)                  # 3 views a place, to be quick
    pim = navmem_lab.TrainedPIM(pim.map, pim.region, pim.view, pim.baseline, data, pim.seed, pim.cameras.settings)
    val = navmem_lab.make_entry_views(pim.cameras, 3, navmem_lab.views_rng(pim.seed, "val_entry"), data,
                                      pim.view.settings.rows)
    read = pim.region.predict(val.images)
    n = len(pim.classes)
    expected = np.array([[np.sum((val.place_class == i) & (read == j)) for j in range(n)] for i in range(n)])
    C = pim.region_confusion()
    np.testing.assert_array_equal(C, expected)
    assert C.sum() == len(val) and pim.region_confusion() is C                      # measured once, kept


def test_navmem_s_module_takes_its_confusion_given_or_says_it_has_none(pim):
    plain = navmem.ProcessingImageModule(pim.map, pim.region, pim.view, pim.cameras.settings)
    world = navmem.World(pim.map, seed=0)
    views = [pim.cameras.render(world.random_pose()) for _ in range(5)]
    left, right = np.stack([v.left for v in views]), np.stack([v.right for v in views])
    for a, b in zip(plain.classify(left, right), pim.classify(left, right)):
        np.testing.assert_array_equal(a, b)                               # the same classifiers, the same reads
    with pytest.raises(NavmemError, match="no measured confusion of its classes of region"):
        plain.region_confusion()
    n = len(pim.classes)
    given = navmem.ProcessingImageModule(pim.map, pim.region, pim.view, confusion=np.eye(n))
    np.testing.assert_array_equal(given.region_confusion(), np.eye(n))
    with pytest.raises(NavmemError, match=f"is {n} x {n} on map 'paper', not \\(2, 2\\)"):
        navmem.ProcessingImageModule(pim.map, pim.region, pim.view, confusion=np.eye(2))
    assert isinstance(pim, navmem.ProcessingImageModule) and repr(plain).startswith(
        f"ProcessingImageModule(map 'paper', {n} classes of region, RegionClassifier(")


def test_what_needs_a_trained_module_refuses_a_plain_one(pim, tmp_path):
    plain = navmem.ProcessingImageModule(pim.map, pim.region, pim.view, confusion=np.eye(len(pim.classes)))
    for call, owner in ((lambda: navmem_lab.evaluate_pim(plain), "evaluate_pim"),
                        (lambda: navmem_lab.save_pim(tmp_path / "p.npz", plain), "save_pim"),
                        (lambda: navmem_lab.view_class_map(plain, "1"), "view_class_map"),
                        (lambda: navmem_lab.with_region_classifier(pim, plain), "with_region_classifier")):
        with pytest.raises(NavmemError, match=f"{owner} needs a TrainedPIM .*not ProcessingImageModule"):
            call()
    assert not (tmp_path / "p.npz").exists()
    given = navmem_lab.TrainedPIM(pim.map, pim.region, pim.view, pim.baseline, pim.data, pim.seed,
                                  confusion=np.ones((len(pim.classes),) * 2))
    assert given.region_confusion().sum() == len(pim.classes) ** 2          # given: not measured again
