"""The Gymnasium environment (optional extra 'gym'), checked with Gymnasium's own tools."""
import inspect
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import navmem
import navmem_lab as lab

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

IDS = lab.register_envs()


def test_one_id_per_bundled_map():
    assert IDS == [lab.gym_env_id(name) for name in navmem.bundled_maps()]
    assert "navmem/Paper-v0" in IDS and "navmem/PaperPainted-v0" in IDS
    assert gym.spec("navmem/Paper-v0").kwargs["map"] == "paper"                   # the alike map, the default
    assert gym.spec("navmem/PaperPainted-v0").kwargs["map"] == "paper-painted"
    assert inspect.signature(lab.NavMemEnv).parameters["map"].default == "paper"
    assert gym.spec("navmem/Paper-v0").max_episode_steps == 150 * 18


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)
    check_env(gym.make(env_id, memory=True, image_size=100, render_mode="rgb_array").unwrapped)


def test_observations_hold_the_senses_and_info_the_ground_truth():
    env = gym.make("navmem/Paper-v0", memory=True)
    obs, info = env.reset(seed=0, options={"start_region": "6", "target": "5"})
    assert set(obs) == {"left", "right", "contacts", "turned_angle"}
    assert info["region"] == "6" and info["target"] == "5" and info["region_kind"] == "corridor"
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(3)        # spin left
        assert obs in env.observation_space
    assert obs["turned_angle"][0] == pytest.approx(20 * 0.12, abs=1e-5)
    assert reward == pytest.approx(-0.01)


def test_reaching_the_target_terminates_with_the_bonus():
    env = gym.make("navmem/Paper-v0")
    x, y = navmem.load_map("paper").region(6).centre
    env.reset(seed=0, options={"start_pose": (x + 0.85, y, 0.0), "target": "5"})  # 5 cm from region 5
    obs, reward, terminated, truncated, info = env.step(0)                         # 3 cm a step
    assert info["region"] == "6" and not terminated and reward == pytest.approx(-0.01)
    obs, reward, terminated, truncated, info = env.step(0)
    assert info["region"] == "5" and terminated and reward == pytest.approx(0.99)


def test_a_seeded_episode_repeats_exactly_and_another_seed_differs():
    def episode(seed):
        env = gym.make("navmem/Loop-v0")
        obs, info = env.reset(seed=seed)
        trace = [info["pose"]]
        rng = np.random.default_rng(seed)
        for _ in range(50):
            obs, r, term, trunc, info = env.step(int(rng.integers(6)))
            trace.append((info["pose"], r, obs["left"].tobytes()))
        return trace
    assert episode(4) == episode(4)
    assert episode(4) != episode(5)


def test_pickle_round_trip_continues_identically():
    env = gym.make("navmem/Tmaze-v0")
    env.reset(seed=2)
    env.step(0)
    copy = pickle.loads(pickle.dumps(env))
    for action in (0, 1, 3, 0, 5):
        a, b = env.step(action), copy.step(action)
        assert a[4]["pose"] == b[4]["pose"] and (a[0]["left"] == b[0]["left"]).all()


def test_sync_vector_environment_steps():
    envs = gym.make_vec("navmem/Loop-v0", num_envs=2, vectorization_mode="sync")
    obs, info = envs.reset(seed=1)
    assert obs["left"].shape == (2, 10, 10, 3)
    obs, reward, terminated, truncated, info = envs.step(np.array([0, 3]))
    assert reward.shape == (2,)
    envs.close()


def test_rgb_array_render_is_an_image():
    env = gym.make("navmem/Loop-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


@pytest.mark.parametrize("size", [10, 36, 64, 84, 100, 17])
def test_image_size_reduces_by_the_filter_of_the_papers_10x10(size):
    """Every image_size from 10 to 100 is the camera's images through StereoCameras.reduce, the filter of
    the default 10x10, and within a grey level of Pillow's bilinear reduction (the filter the paper names)."""
    from PIL import Image
    env = gym.make("navmem/Paper-v0", image_size=size)
    assert env.observation_space["left"].shape == (size, size, 3)
    obs, _ = env.reset(seed=1)
    view = env.unwrapped.world.see()
    for side in ("left", "right"):
        full = getattr(view, side)
        assert obs[side].shape == (size, size, 3) and obs[side].dtype == np.uint8
        assert (obs[side] == env.unwrapped.world.cameras.reduce(full, size)).all()
        pillow = np.asarray(Image.fromarray(full).resize((size, size), Image.BILINEAR))
        assert np.abs(obs[side].astype(int) - pillow).max() <= 1
    if size == 10:
        assert (obs["left"] == env.unwrapped.world.cameras.reduce(view.left)).all()    # the default: the paper's


def test_bad_options_are_refused():
    for bad in (9, 101, 36.5, True, "36"):
        with pytest.raises(navmem.NavmemError, match=rf"image_size = {bad!r}: it must be a whole number from 10 to 100: "
                                                     r"10 \(the paper's reduced images, the default\), 36, 64 or 84"):
            gym.make("navmem/Loop-v0", image_size=bad)
    env = gym.make("navmem/Loop-v0")
    with pytest.raises(navmem.NavmemError, match="unknown reset options \\['goal'\\]"):
        env.reset(seed=0, options={"goal": "3"})
    with pytest.raises(navmem.NavmemError, match="has no region '99'"):
        env.reset(seed=0, options={"target": 99})
    env.reset(seed=0)
    for bad in ("fly", 6, -1):
        with pytest.raises(navmem.NavmemError, match=r"action .* is not in Discrete\(6\) \(0 \.\. 5: forward"):
            env.unwrapped.step(bad)
    env.unwrapped.step(np.int64(5))                                 # numpy integers are actions too


IMPORT_ORDERS = {                          # what a process imports before gymnasium.make, and the ids it makes
    "navmem_lab first": ("import navmem_lab, gymnasium", ""),
    "gymnasium first": ("import gymnasium, navmem_lab", ""),
    "navmem_lab first, with the prefix": ("import navmem_lab, gymnasium", "navmem_lab:"),
    "only gymnasium, with the prefix": ("import gymnasium", "navmem_lab:"),
    "navmem only, with the prefix": ("import navmem, gymnasium", "navmem_lab:"),
}


@pytest.mark.parametrize("env_id", IDS)
def test_every_id_has_its_card_in_the_guide(env_id):
    """As MiniGrid's pages do: a card per registered id, with its time limit as registered."""
    page = (Path(navmem.__file__).resolve().parent / "docs" / "guide" / "gymnasium.rst").read_text(encoding="utf-8")
    card = page[page.index(f"``{env_id}``\n   **Description**"):]
    card = " ".join(card[:card.index("\n\n")].split())                    # its words, however wrapped
    for part in ("**Description**", "**Action space**: ``Discrete(6)``", "**Observation space**", "**Rewards**",
                 "**Termination**"):
        assert part in card, (env_id, part)
    assert f"truncated after {gym.spec(env_id).max_episode_steps} steps." in card
    regions = len(navmem.load_map(gym.spec(env_id).kwargs["map"]).regions)
    assert f"{regions} regions" in card or f"{regions} alike regions" in card


@pytest.mark.parametrize("order", IMPORT_ORDERS)
def test_every_id_is_made_whatever_was_imported_first(order):
    """Each order in a fresh process of its own: importing navmem_lab registers the ids whenever
    gymnasium is installed, and the "navmem_lab:" prefix works even when navmem_lab is loaded already."""
    imports, prefix = IMPORT_ORDERS[order]
    code = (f"{imports}\nfor env_id in {IDS!r}:\n"
            f"    env = gymnasium.make({prefix!r} + env_id)\n"
            "    print(env_id, env.unwrapped.world.map.name, env.reset(seed=0)[1]['region'])\n")
    env = dict(os.environ, PYTHONPATH=str(Path(navmem.__file__).resolve().parent))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    made = [line.split() for line in out.stdout.splitlines()]
    assert [(i, name) for i, name, _ in made] == [(lab.gym_env_id(m), m) for m in navmem.bundled_maps()]
    assert all(region in navmem.load_map(name).labels for _, name, region in made)


def test_navmem_imports_without_gymnasium_and_says_how_to_get_it():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "import navmem, navmem_lab as lab\n"
            "try:\n    lab.NavMemEnv\nexcept navmem.NavmemError as e:\n    print(e)\n")
    env = dict(os.environ, PYTHONPATH=str(Path(navmem.__file__).resolve().parent))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert "pip install 'navmem[gym]'" in out.stdout


@pytest.mark.parametrize("kwargs", [{}, {"memory": True, "image_size": 100}, {"image_size": 36}])
def test_the_vector_env_is_sync_vector_env_over_single_envs_step_for_step(kwargs):
    """make_vec(vector_entry_point) against SyncVectorEnv over single envs, the same seeds: the same
    observations, rewards, terminations and truncations, through the time limit and autoresets."""
    n = 3
    vec = gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="vector_entry_point",
                             max_episode_steps=20, **kwargs)
    sync = gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="sync", max_episode_steps=20,
                              **kwargs)
    assert isinstance(vec, lab.NavMemVectorEnv) and vec.observation_space == sync.observation_space
    a, _ = vec.reset(seed=7)
    b, _ = sync.reset(seed=7)
    assert all((a[k] == b[k]).all() for k in b)
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(70):
        act = rng.integers(6, size=n)
        a, ra, ta, ua, ai = vec.step(act)
        b, rb, tb, ub, _ = sync.step(act)
        assert all((a[k] == b[k]).all() for k in b), t
        assert (ra == rb).all() and (ta == tb).all() and (ua == ub).all(), t
        ended += int((ta | ua).sum())
    assert ended >= n * 3                               # every env was reset along the way
    with pytest.raises(navmem.NavmemError, match=r"NavMemVectorEnv.step takes \(3,\) actions"):
        vec.step(np.zeros(2, int))


def same_info(native: dict, sync: dict) -> bool:
    """The native vector env's info against SyncVectorEnv's: the same keys in the same order, the
    same masks, the same values (pose: an (n, 3) array there, a Pose per sub-environment here)."""
    assert list(native) == list(sync)
    for key, value in sync.items():
        ours = native[key]
        if key == "pose":
            assert ours.shape == (len(value), 3) and (ours == np.array([tuple(p) for p in value])).all()
        else:
            assert ours.dtype == value.dtype and ours.shape == value.shape and (ours == value).all(), key
    return True


def test_the_vector_env_renders_and_informs_as_sync_does():
    """render_mode="rgb_array": the same frames (a tuple, one per sub-environment) and the same info
    (region_kind and the _key masks too) as SyncVectorEnv, through the time limit and autoresets."""
    n = 2
    vec = gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="vector_entry_point",
                       max_episode_steps=6, render_mode="rgb_array")
    sync = gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="sync", max_episode_steps=6,
                        render_mode="rgb_array")
    assert vec.render_mode == sync.render_mode == "rgb_array" and vec.metadata["render_modes"] == ["rgb_array", "human"]
    (_, ai), (_, bi) = vec.reset(seed=3), sync.reset(seed=3)
    assert same_info(ai, bi) and {"region_kind", "_region_kind", "_pose"} <= set(ai)
    rng = np.random.default_rng(1)
    kinds = set()
    for t in range(16):
        act = rng.integers(6, size=n)
        *_, ai = vec.step(act)
        *_, bi = sync.step(act)
        assert same_info(ai, bi), t
        frames, theirs = vec.render(), sync.render()
        assert isinstance(frames, tuple) and len(frames) == n
        assert all(f.dtype == np.uint8 and (f == g).all() for f, g in zip(frames, theirs)), t
        kinds |= set(ai["region_kind"])
    assert kinds <= {r.kind for r in navmem.load_map("paper").regions} | {None} and len(kinds) >= 2
    assert gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="vector_entry_point").render() is None
    with pytest.raises(navmem.NavmemError, match="render_mode 'video' is not one of rgb_array, human"):
        gym.make_vec("navmem/Paper-v0", num_envs=n, vectorization_mode="vector_entry_point", render_mode="video")


def test_the_vector_env_draws_every_robot_in_one_window_in_human_mode(monkeypatch):
    monkeypatch.setattr(lab.envs, "interactive_backend", lambda: True)        # Agg draws, and pause just waits
    vec = gym.make_vec("navmem/Loop-v0", num_envs=3, vectorization_mode="vector_entry_point", render_mode="human")
    frames = lab.NavMemVectorEnv(3, "loop", render_mode="rgb_array")
    for env in (vec, frames):
        env.reset(seed=0)
        env.step(np.array([0, 3, 5]))
    shown = np.asarray(vec.unwrapped._figure.axes[0].images[0].get_array())
    f = frames.render()
    h, w, _ = f[0].shape
    assert shown.shape == (2 * h, 2 * w, 3)                                  # a 2 x 2 grid, the last one blank
    assert (shown[:h, :w] == f[0]).all() and (shown[:h, w:] == f[1]).all() and (shown[h:, :w] == f[2]).all()
    assert (shown[h:, w:] == 250).all()
    vec.close()
    assert vec.unwrapped._figure is None


# -- human rendering, and the paper's percepts as a discrete observation ----------------

def test_human_mode_renders_on_reset_and_warns_once_without_a_display(monkeypatch):
    import warnings
    drawn = []
    monkeypatch.setattr(lab.envs, "_WARNED", [])
    env = lab.NavMemEnv("loop", render_mode="human")
    real = env.render
    monkeypatch.setattr(env, "render", lambda: drawn.append(1) or real())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.reset(seed=0)
        assert drawn == [1]                                     # a picture before any step
        for _ in range(3):
            env.step(0)
    said = [w for w in caught if "render_mode='human' needs a display" in str(w.message)]
    assert len(said) == 1 and len(drawn) == 4


def test_percepts_pass_check_env_and_are_the_paper_classes():
    base = gym.make("navmem/Paper-v0")
    env = lab.PerceptObservation(base)
    check_env(env, skip_render_check=True)
    flat = lab.DiscreteObservation(lab.PerceptObservation(gym.make("navmem/Paper-v0")))
    check_env(flat, skip_render_check=True)
    m = navmem.load_map("paper")
    classes = navmem.classes_of_region(m)
    assert env.region_classes == classes + (None,) and len(classes) == 7       # the alike map: shapes, not places
    assert env.observation_space.nvec.tolist() == [8, 27, 6, 8] and flat.observation_space.n == 8 * 27 * 6 * 8
    x, y = m.region(6).centre                                   # corridor 6 runs east-west
    obs, _ = env.reset(seed=0, options={"start_pose": (x, y, math.pi / 2), "target": "5"})
    world = env.unwrapped.world
    truth = navmem.GroundTruthPerception()(world)
    assert env.region_classes[obs[0]] is None, "facing north, its way in (south) is a wall: not known"
    assert obs[1] == truth[1] and obs[2] == world.class_of_contact - 5
    assert obs[3] == 0
    for _ in range(40):                                          # facing a wall, press on: a front contact
        obs, *_ = env.step(0)
    assert navmem.CONTACT_CLASSES[obs[2] + 5] == "front"
    for _ in range(14):                                          # 14 spins left: 96 deg, the third arc of 45
        obs, *_ = env.step(3)
    assert obs[3] == navmem.turned_angle_class(env.unwrapped.turned, 8) == 2
    labels = lab.PerceptObservation(gym.make("navmem/Paper-v0"), region="label")    # the oracle: the place itself
    obs, _ = labels.reset(seed=0, options={"start_pose": (x, y, math.pi / 2), "target": "5"})
    assert labels.region_classes[obs[0]] == "6" and len(labels.region_classes) == 19
    s, _ = flat.reset(seed=0, options={"start_pose": (x, y, 0.0), "target": "5"})   # facing east: came in by W
    assert flat.unravel(s)[0] == classes.index("corridor")
    obs, _ = env.reset(seed=0, options={"start_pose": (x, y, 0.0), "target": "5"})
    for _ in range(60):                                          # drive east into crossing 5, entered by its W side
        obs, *_ = env.step(0)
        if env.unwrapped.world.region.label == "5" and obs[3] == 0:
            break
    assert env.unwrapped.world.region.label == "5"
    assert env.region_classes[obs[0]] == navmem.class_of_region(m, m.region(5), "W")
    opposite = {"N": "S", "S": "N", "E": "W", "W": "E"}
    for reg in (r for r in m.regions if r.kind in ("curve", "three_way")):    # a start: the way in is behind it
        for side in reg.openings:
            pose = (*reg.centre, navmem.SIDE_HEADING[opposite[side]])
            obs, _ = env.reset(seed=0, options={"start_pose": pose, "target": "5" if reg.label != "5" else "6"})
            assert env.region_classes[obs[0]] == navmem.class_of_region(m, reg, side), (reg.label, side)
    with pytest.raises(navmem.NavmemError, match="'class' or 'label'"):
        lab.PerceptObservation(gym.make("navmem/Paper-v0"), region="kind")
    with pytest.raises(navmem.NavmemError, match="wraps a NavMemEnv"):
        lab.PerceptObservation(gym.make("CartPole-v1"))
