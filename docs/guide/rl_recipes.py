"""The recipes of the guide's "RL libraries" page (docs/guide/rl-libraries.rst): Stable-Baselines3
on navmem's Gymnasium environments. The page shows this file's functions, and
tests/lab/test_rl_recipes.py runs each of them, so the two cannot drift apart.

Needs Stable-Baselines3 (it brings torch), which navmem does not depend on::

    pip install stable-baselines3

Run as a script, it measures every recipe (steps/s while it learns, beside the raw
environment's) and what it learns in a budget, and prints the page's table::

    python docs/guide/rl_recipes.py                     # every recipe, 50,000 steps each
    python docs/guide/rl_recipes.py ppo_small --steps 20000 --threads 1
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np
import torch
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

import navmem_lab

ENV_ID = "navmem/Paper-v0"
TASK = {"target": "16"}         # one fixed target: the observation does not say which region is wanted


# -- the paper's 10x10 images: a features extractor of their size ------------------------

class SmallImages(BaseFeaturesExtractor):
    """Features of navmem's observation for images too small for SB3's NatureCNN (it needs 36x36):
    both cameras stacked into 6 channels, two 3x3 convolutions, then the contact bits (and the
    turned angle, with memory=True) beside them."""

    def __init__(self, observation_space, image_features: int = 64):
        channels, height, width = observation_space["left"].shape          # SB3 has put channels first
        self.others = [key for key in observation_space.spaces if key not in ("left", "right")]
        extra = sum(int(np.prod(observation_space[key].shape)) for key in self.others)
        super().__init__(observation_space, features_dim=image_features + extra)
        self.cnn = nn.Sequential(
            nn.Conv2d(2 * channels, 16, kernel_size=3), nn.ReLU(),              # 10x10 -> 8x8
            nn.Conv2d(16, 32, kernel_size=3, stride=2), nn.ReLU(),              # 8x8 -> 3x3
            nn.Flatten())
        with torch.no_grad():
            flat = self.cnn(torch.zeros(1, 2 * channels, height, width)).shape[1]
        self.linear = nn.Sequential(nn.Linear(flat, image_features), nn.ReLU())

    def forward(self, obs):
        images = torch.cat([obs["left"], obs["right"]], dim=1)             # SB3 has scaled them to 0..1
        others = [obs[key].flatten(1).float() for key in self.others]
        return torch.cat([self.linear(self.cnn(images)), *others], dim=1)


def ppo_small(seed: int = 0, n_envs: int = 4):
    """PPO on the paper's 10x10 images, with the features extractor above."""
    env = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs=dict(TASK, memory=True))
    return PPO("MultiInputPolicy", env, policy_kwargs={"features_extractor_class": SmallImages},
               n_steps=256, batch_size=256, seed=seed)


# -- 36x36 images: SB3's own policy ----------------------------------------------------------

def ppo_36(seed: int = 0, n_envs: int = 4):
    """PPO on 36x36 images with SB3's own MultiInputPolicy (a NatureCNN per camera)."""
    env = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs=dict(TASK, memory=True, image_size=36))
    return PPO("MultiInputPolicy", env, n_steps=256, batch_size=256, seed=seed)


def replay_bytes(env, buffer_size: int) -> int:
    """What a replay buffer of ``buffer_size`` transitions keeps of ``env``'s observations [bytes]:
    each observation twice (before and after the step), as SB3's DictReplayBuffer does."""
    return 2 * buffer_size * sum(int(np.prod(s.shape)) * s.dtype.itemsize
                                 for s in env.observation_space.spaces.values())


def dqn_36(seed: int = 0, buffer_size: int = 50_000):
    """DQN on 36x36 images with a replay buffer that fits a small machine: SB3's default of a
    million transitions would keep 15.6 GB of them (replay_bytes), 50,000 keep 0.78 GB."""
    env = make_vec_env(ENV_ID, n_envs=1, seed=seed, env_kwargs=dict(TASK, memory=True, image_size=36))
    return DQN("MultiInputPolicy", env, buffer_size=buffer_size, learning_starts=1000,
               exploration_fraction=0.2, seed=seed)


# -- the paper's percepts: four small numbers, an MLP ----------------------------------------

def ppo_percepts(seed: int = 0, n_envs: int = 4):
    """PPO with SB3's MlpPolicy on PerceptObservation: the class of region, of view, of contact and
    of turned angle, one-hot encoded by SB3 (8 + 27 + 6 + 8 inputs on the paper map)."""
    env = make_vec_env(ENV_ID, n_envs=n_envs, seed=seed, env_kwargs=TASK,
                       wrapper_class=navmem_lab.PerceptObservation)
    return PPO("MlpPolicy", env, n_steps=256, batch_size=256, seed=seed)


RECIPES = {"ppo_small": ppo_small, "ppo_36": ppo_36, "dqn_36": dqn_36, "ppo_percepts": ppo_percepts}


# -- what the page's figures come from -------------------------------------------------------

def recipe_env(name: str):
    """One environment of a recipe, as its model sees it (for the raw speed and the evaluation)."""
    env = RECIPES[name](n_envs=1) if name != "dqn_36" else RECIPES[name](buffer_size=1)
    return env.get_env().envs[0]


def timed(work) -> tuple:
    """Run ``work()``; its wall-clock and this process's CPU time [s] (the CPU time stays what it
    is on a machine busy with other work; the wall-clock is what a student waits)."""
    wall, cpu = time.perf_counter(), time.process_time()
    work()
    return time.perf_counter() - wall, time.process_time() - cpu


def raw_steps(env, steps: int = 2000, seed: int = 0) -> None:
    """Step the environment alone ``steps`` times with random actions, resets included."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        if terminated or truncated:
            env.reset()


def evaluate(model, env, episodes: int = 10, seed: int = 100) -> dict:
    """``model`` (None: random actions) on ``episodes`` episodes of ``env``, with the policy's
    sampled actions: the share that reach the target, the mean steps and the mean return."""
    reached, steps, returns = [], [], []
    rng = np.random.default_rng(seed)
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done, total, n = False, 0.0, 0
        while not done:
            if model is None:
                action = int(rng.integers(env.action_space.n))
            else:
                action = int(model.predict(obs, deterministic=False)[0])
            obs, reward, terminated, truncated, _ = env.step(action)
            done, total, n = terminated or truncated, total + reward, n + 1
        reached.append(terminated)
        steps.append(n)
        returns.append(total)
    return {"reached": float(np.mean(reached)), "steps": float(np.mean(steps)), "return": float(np.mean(returns))}


def measure(name: str, steps: int, episodes: int, seed: int = 0) -> dict:
    """Learn recipe ``name`` for ``steps`` steps, timed, and evaluate it against random actions."""
    env = recipe_env(name)
    raw = timed(lambda: raw_steps(env, 2000))
    model = RECIPES[name](seed=seed)
    learning = timed(lambda: model.learn(steps))
    scores = {"random": evaluate(None, env, episodes), "learned": evaluate(model, env, episodes)} if episodes else {}
    return {"recipe": name, "raw": [2000 / t for t in raw], "learning": [steps / t for t in learning],
            "seconds": learning[0], **scores}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recipes", nargs="*", metavar="recipe", help=f"some of {', '.join(RECIPES)} (default: all)")
    parser.add_argument("--steps", type=int, default=50_000, help="steps each recipe learns")
    parser.add_argument("--episodes", type=int, default=10, help="episodes each evaluation runs (0: none)")
    parser.add_argument("--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    args = parser.parse_args(argv)
    unknown = [name for name in args.recipes if name not in RECIPES]
    if unknown:
        parser.error(f"no recipe {', '.join(unknown)}: the recipes are {', '.join(RECIPES)}")
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; {args.steps} steps a recipe, "
          f"{args.episodes} episodes an evaluation (reached / mean steps / mean return); steps/s by the "
          "wall-clock (by this process's CPU time)")
    for name in args.recipes or RECIPES:
        r = measure(name, args.steps, args.episodes)
        line = (f"{name:13s} raw {r['raw'][0]:5.0f} ({r['raw'][1]:5.0f}) steps/s, learning {r['learning'][0]:4.0f} "
                f"({r['learning'][1]:4.0f}) steps/s, {r['seconds']:.0f} s")
        for who in ("random", "learned") if args.episodes else ():
            line += f" | {who} {r[who]['reached']:.0%} / {r[who]['steps']:.0f} / {r[who]['return']:.2f}"
        print(line, flush=True)


if __name__ == "__main__":
    gymnasium.logger.min_level = 40          # the checker's warnings once, not on every make
    main()
