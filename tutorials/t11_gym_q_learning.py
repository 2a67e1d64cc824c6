# %% [markdown]
# # Tutorial 11: tabular Q-learning on the Gymnasium environment
#
# navmem's robot is also a [Gymnasium](https://gymnasium.farama.org)
# environment (`pip install ".[gym]"`). Its raw observation is two camera
# images and four contact bits; `PerceptObservation` turns it into what the
# paper's robot perceives: the class of region, the class of view, the class
# of contact and the class of turned angle. `DiscreteObservation` makes
# those four one state index, so that a plain Q-table can learn on it: a
# whole reinforcement-learning loop, with no behaviours and no coordinator,
# in about forty lines.
#
# The task: on the small `loop` map, from region 1 to region 3 (two regions
# on). Rewards are the environment's: -0.01 a step, -0.1 more on touching a
# wall, +1 on arriving. Figures go to `tutorials/output/` (or
# `$NAVMEM_OUT`); the small budget learns for 20 episodes (seconds: it only shows the loop runs),
# `NAVMEM_BUDGET=full` for 600.

# %%
import gymnasium
import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import OUT, budget

EPISODES = budget(small=20, full=600, test=5)

# %% [markdown]
# ## The environment, seen through the paper's percepts
#
# `gymnasium.make` builds the environment with its time limit;
# `PerceptObservation` uses the true class of region (what the views tell on
# entering a region; on the loop map, painted, it includes the region's
# colour) and the true distances for the classes (`navmem.GroundTruthPerception`: nothing to train, nothing
# rendered for them). Pass `perceive=navmem.PIMPerception(pim, region="pim")`
# to see through a trained image module instead.

# %%
env = lab.DiscreteObservation(lab.PerceptObservation(gymnasium.make("navmem/Loop-v0", max_episode_steps=300)))
task = {"start_region": "1", "target": "3"}
state, info = env.reset(seed=0, options=task)
print("states:", env.observation_space.n, "actions:", env.action_space.n, "(", ", ".join(navmem.ACTION_NAMES), ")")
print("first state", state, "= (class of region, of view, of contact, of turned angle)", env.unravel(state))

# %% [markdown]
# ## The loop: act epsilon-greedily, update with the paper's eq. 1
#
# `navmem.choose_action` is epsilon-greedy with random tie-breaking and
# `navmem.q_update` is the Q update (the target is the reward alone when
# the episode terminates). Exploration decays from 1 to 0.05.

# %%
rng = np.random.default_rng(0)
q = np.zeros((env.observation_space.n, env.action_space.n))
steps, returns = [], []
for episode in range(EPISODES):
    state, _ = env.reset(seed=episode, options=task)
    epsilon, total, done, n = max(0.05, 1.0 - episode / (0.6 * EPISODES)), 0.0, False, 0
    while not done:
        action = navmem.choose_action(q[state], epsilon, rng)
        nxt, reward, terminated, truncated, _ = env.step(action)
        q[state, action] = navmem.q_update(q, state, action, reward, nxt, alpha=0.45, gamma=0.99,
                                           terminal=terminated)
        state, total, n, done = nxt, total + reward, n + 1, terminated or truncated
    steps.append(n if terminated else np.nan)
    returns.append(total)
reached = np.isfinite(steps)
print(f"reached region 3 in {reached.sum()} of {EPISODES} episodes; "
      f"in the last fifth {reached[-(EPISODES // 5):].mean():.0%}")
fifth = EPISODES // 5
print(f"mean return, first fifth {np.mean(returns[:fifth]):+.2f}, last fifth {np.mean(returns[-fifth:]):+.2f}")

# %% [markdown]
# ## The learning curve

# %%
fig, ax = plt.subplots(figsize=(7, 3), layout="constrained")
ax.plot(returns, ".", color="tab:blue", ms=4, label="one episode")
ax.plot(lab.running_mean(returns, 10), color="k", label="mean of the last 10")
ax.set_xlabel("episode")
ax.set_ylabel("return")
ax.set_title("Q-learning on navmem/Loop-v0 through PerceptObservation, region 1 to 3")
ax.legend(fontsize=8)
fig.savefig(OUT / "t11_learning_curve.png", dpi=100)
print("wrote", OUT / "t11_learning_curve.png", "; states visited:", int((q != 0).any(axis=1).sum()))

# %% [markdown]
# With `NAVMEM_BUDGET=full` (600 episodes, seed 0) the run printed a mean
# return of -15.79 in the first fifth and -4.83 in the last, but that is
# almost all learning to keep off the walls: the robot reached region 3 in
# 25 of the 600 episodes and in 2% of the last fifth, and a return near -3
# is an episode that timed out (300 steps) without touching a wall. The
# table visited 1,485 of its 16,848 states. One table for the whole route,
# on the class of region, does not learn the route in this budget.
#
# ## What to take away
# - The paper's percepts are a small discrete state: a table learns on it
#   where the raw images would need a network.
# - One table for the whole route is what the paper avoids: its coordinator
#   picks a behaviour per region, each with its own small table (tutorials
#   6 to 8). Compare how long each takes to learn.

# %% [markdown]
# ## Exercises
#
# 1. Run the loop for 200 episodes with epsilon 0.05, 0.1 and 0.3. Which
#    learns fastest, and which ends with the highest return in the last
#    fifth?
# 2. Wrap the environment to give only the class of view and the class of
#    contact (no turned angle): how many states are left, and does the agent
#    still reach region 3?
# 3. Use `gymnasium.make_vec` with 4 environments and the same loop: what
#    changes in the code, and how many episodes a second does it run?
