"""The RL libraries page's recipes (docs/guide/rl_recipes.py), run as the page shows them, when
Stable-Baselines3 is installed: each builds its model, learns a few hundred steps, saves, loads
and predicts. SB3 (and torch) are no dependency of navmem, not even of the test extra."""
import importlib.util
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("stable_baselines3", reason="the RL libraries page's recipes need Stable-Baselines3 "
                                                "(pip install stable-baselines3), which navmem does not depend on")

import gymnasium as gym  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

import navmem_lab  # noqa: E402, F401  (registers the ids)

RECIPES_FILE = Path(__file__).resolve().parents[2] / "docs" / "guide" / "rl_recipes.py"


@pytest.fixture(scope="module", autouse=True)
def one_torch_thread():
    """As the page advises: torch's thread a core, on a small machine, waits more than it works."""
    import torch
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def recipes():
    spec = importlib.util.spec_from_file_location("rl_recipes", RECIPES_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["ppo_small", "ppo_36", "dqn_36", "ppo_percepts"])
def test_a_recipe_builds_learns_saves_loads_and_predicts(recipes, name, tmp_path):
    small = {"dqn_36": {"buffer_size": 500}}.get(name, {"n_envs": 2})
    model = recipes.RECIPES[name](seed=0, **small)
    if name == "dqn_36":
        model.learning_starts = 100                          # so that a few hundred steps train it
    else:
        model.n_steps = 64                                   # a rollout of 2 x 64 steps, not 4 x 256
        model.batch_size = 64
        model.n_epochs = 2
        model._setup_model()
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(300)
    assert model.num_timesteps >= 300
    assert any(not (a == b.detach()).all() for a, b in zip(before, model.policy.parameters())), "nothing learnt"
    model.save(tmp_path / name)
    loaded = type(model).load(tmp_path / name)
    env = model.get_env()
    obs = env.reset()
    ours, _ = model.predict(obs, deterministic=True)
    theirs, _ = loaded.predict(obs, deterministic=True)
    assert ours.shape == (env.num_envs,) and (ours == theirs).all()
    assert all(env.action_space.contains(int(a)) for a in theirs)


@pytest.mark.parametrize("first", ["navmem_lab", "stable_baselines3"])
def test_make_vec_env_finds_the_ids_whichever_was_imported_first(first):
    imports = {"navmem_lab": "import navmem_lab\nfrom stable_baselines3.common.env_util import make_vec_env",
               "stable_baselines3": "from stable_baselines3.common.env_util import make_vec_env\nimport navmem_lab"}
    code = imports[first] + "\nprint(make_vec_env('navmem/Loop-v0', n_envs=2).observation_space['left'].shape)"
    env = dict(os.environ, PYTHONPATH=str(RECIPES_FILE.parents[2]))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["(10,", "10,", "3)"]


def test_sb3s_check_env_has_nothing_to_say_at_36_and_warns_at_10():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gym.make("navmem/Paper-v0", image_size=36, memory=True).unwrapped)
    assert [str(w.message) for w in caught] == []
    with pytest.warns(UserWarning, match="36x36"):
        check_env(gym.make("navmem/Paper-v0").unwrapped)


def test_the_replay_buffer_size_is_what_sb3_allocates(recipes):
    from stable_baselines3.common.buffers import DictReplayBuffer
    env = gym.make("navmem/Paper-v0", image_size=36, memory=True)
    buffer = DictReplayBuffer(100, env.observation_space, env.action_space)
    kept = sum(a.nbytes for a in (*buffer.observations.values(), *buffer.next_observations.values()))
    assert recipes.replay_bytes(env, 100) == kept
    assert recipes.replay_bytes(env, 1_000_000) / 1e9 == pytest.approx(15.6, abs=0.05)


def test_the_page_shows_the_recipes_file_and_every_recipe(recipes):
    page = (RECIPES_FILE.parent / "rl-libraries.rst").read_text(encoding="utf-8")
    for name in recipes.RECIPES:
        assert f":pyobject: {name}" in page, name
    assert ":pyobject: SmallImages" in page and "literalinclude:: rl_recipes.py" in page
    np.testing.assert_equal(sorted(recipes.RECIPES), sorted(["ppo_small", "ppo_36", "dqn_36", "ppo_percepts"]))
