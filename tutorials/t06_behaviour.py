# %% [markdown]
# # Tutorial 6: one behaviour learned with Q-learning
#
# The lower level of the paper's system is a set of *behaviours*, each
# with its own Q-table, learned with Q-learning. This tutorial learns the
# simplest one, "cross corridor", as in the paper's Figures 4 to 7:
#
# 1. its state: the class of view and the class of contact (it moves "at
#    sight");
# 2. the Q update, by hand, on transitions the robot really makes;
# 3. learning over many activations, and the reward of each;
# 4. testing with exploration off, and what the table has learned.
#
# The class of view here comes from `GroundTruthPerception`: the true
# distances ahead and at both edges of the field of view, each near, middle
# or far (27 classes). It needs no training and no rendering, so learning
# is fast; tutorial 5's View Classifier gives the same kind of answer from
# the cameras.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). The small budget
# learns for 3,000 decisions; `NAVMEM_BUDGET=full` for the paper's 10,000.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import OUT, budget, save

ITERATIONS = budget(small=3_000, full=10_000, test=600)

# %% [markdown]
# ## The behaviour and its table
# A behaviour is a plugin (tutorial 9): a few constants saying what it is
# for. `navmem.behaviour_registry()` holds the sixteen (the paper's
# fifteen and turn_back), found on first use.
# Its Q-table has a cell for every combination of its inputs, and in
# each cell one value per action.

# %%
registry = navmem.behaviour_registry()
cross = registry["cross_corridor"]
print(cross)
print("inputs:", cross.inputs, " ends when:", cross.ends)
print("rewards:", cross.rewards)
perceive = navmem.GroundTruthPerception()
q = navmem.new_q_table(cross, perceive.n_views, arcs=8)
print("Q-table (class of view, class of contact, class of turned angle, action):", q.shape)
print("actions:", navmem.ACTION_NAMES)

# %% [markdown]
# ## The Q update by hand
# The paper's equation 1:
#
#     Q(s, a) <- Q(s, a) + α [R + γ max_a' Q(s', a') - Q(s, a)]
#
# with α = 0.45 and γ = 0.8. Put the robot just inside corridor 6 by its
# west side, heading east, and drive it forward one decision at a time.
# navmem holds each decision's action for 4 physics steps (12 cm forward);
# the reward is +2 a metre of progress towards the far door, -1 for a
# decision that ends touching a wall, and +10 for leaving into the right
# region. Each transition (s, a, R, s') updates one cell.

# %%
paper = navmem.load_map("paper")
world = navmem.World(paper, pose=(1.95, 4.45, math.radians(5)))
alpha, gamma = navmem.LearningSettings().alpha, navmem.LearningSettings().gamma
door = paper.door("6", "5")                                  # where cross corridor should leave
forward = navmem.ACTION_NAMES.index("forward")


def state_now():
    label, view = perceive(world)
    return label, navmem.behaviour_state(cross, view, world.class_of_contact, 0)


def drive_forward(q, verbose):
    """Drive corridor 6 from its west end with 'forward' only, a Q update each decision; the cells met."""
    world.reset((1.95, 4.45, math.radians(5)))
    label, s = state_now()
    met = []
    for decision in range(1, 40):
        before = math.dist(world.pose[:2], door)
        for _ in range(4):
            step = world.step("forward")
        label, s2 = state_now()
        reward = cross.rewards["progress"] * (before - math.dist(world.pose[:2], door))
        reward += cross.rewards["contact"] if step.class_of_contact != navmem.NO_CONTACT else 0.0
        terminal = label != "6"
        if terminal:
            reward += cross.rewards["right_region" if label == "5" else "wrong_region"]
        target = reward if terminal else reward + gamma * q[s2].max()
        new = navmem.q_update(q, s, forward, reward, s2, alpha, gamma, terminal)
        assert math.isclose(new, q[s][forward] + alpha * (target - q[s][forward]))
        if verbose:
            print(f"decision {decision:2d}: s = (view {s[0]:2d}, contact {s[1] + 5}), R = {reward:+.2f}, "
                  f"max Q(s') = {0 if terminal else q[s2].max():.2f}: Q(s, forward) {q[s][forward]:.3f} -> {new:.3f}")
        q[s][forward] = new                                      # q_update returns the value; we store it
        met += [s] if s not in met else []
        s = s2
        if terminal:
            if verbose:
                print(f"left corridor 6 into region {label}")
            return met


met = drive_forward(q, verbose=True)

# %% [markdown]
# Along the corridor the class of view changes little, so most decisions
# stay in the same cell and bootstrap from it. Only the last one, through
# the door, earns the +10. Drive the same route a few more times: the value
# at the door travels back, one transition at a time, to the cells met
# before it.

# %%
print("run  " + "  ".join(f"Q(view {c[0]:2d}, fwd)" for c in met))
for run in range(1, 7):
    if run > 1:
        drive_forward(q, verbose=False)
    print(f"{run:3d}  " + "  ".join(f"{q[c][forward]:15.3f}" for c in met))

# %% [markdown]
# ## Learning
# `train_behaviour` does all of this for many *activations*: each starts
# just inside a corridor of the map by one of its ends, runs until the robot
# leaves the region (or time runs out), and chooses actions ε-greedily with
# ε = e^(-n/1000) after n decisions (the paper's e^-n, stretched so that
# exploring does not stop after a handful of steps). Every decision is also
# replayed in 5 Dyna planning updates from a model of what was seen.

# %%
learner = navmem.train_behaviour("paper", cross, ITERATIONS, seed=0)
history = learner.history
print(learner)
right = np.array([a.outcome == "right_region" for a in history])
for start in range(0, len(history), max(1, len(history) // 6)):
    chunk = history[start:start + max(1, len(history) // 6)]
    print(f"activations {start + 1:4d}-{start + len(chunk):4d}: "
          f"{100 * np.mean([a.outcome == 'right_region' for a in chunk]):5.1f}% right region, "
          f"mean reward {np.mean([a.reward for a in chunk]):+6.2f}, "
          f"contacts {np.mean([a.contacts for a in chunk]):.1f}")
lab.plot_activations(history, OUT / "t06_fig4_learning_reward.png", "cross corridor, learning (cf. Fig. 4)")
lab.plot_activations(history, OUT / "t06_fig5_learning_contacts.png",
                     "cross corridor, contacts while learning (cf. Fig. 5)", what="contacts")
print("wrote", OUT / "t06_fig4_learning_reward.png", "and", OUT / "t06_fig5_learning_contacts.png")

# %% [markdown]
# ## Testing
# Exploration off and no more learning: the robot follows its table.

# %%
tests = learner.test(40, seed=1)
ok = sum(a.outcome == "right_region" for a in tests)
print(f"testing: {ok}/{len(tests)} activations leave by the right side; "
      f"mean reward {np.mean([a.reward for a in tests]):+.2f}, contacts {np.mean([a.contacts for a in tests]):.2f}")
lab.plot_activations(tests, OUT / "t06_fig6_testing_reward.png", "cross corridor, testing (cf. Fig. 6)")
print("wrote", OUT / "t06_fig6_testing_reward.png")

# %% [markdown]
# ## What the table says
# Left: the greedy action of every cell the robot visited, by class of view
# (down) and class of contact (across). Right: five test activations in
# corridor 6, each from a random pose by its west end. To draw them we wrap
# the perception in a class that notes where the robot is every time it
# looks. Look where the paths run and how often they touch a wall (the
# contacts of testing above): a contact costs 1, the right door pays 10.

# %%
class Trace(navmem.GroundTruthPerception):
    """The ground truth perception, noting the robot's position each time it looks."""

    def __init__(self):
        super().__init__()
        self.path = []

    def __call__(self, world):
        self.path.append(world.pose[:2])
        return super().__call__(world)


table = learner.q[:, :, 0, :]                       # (class of view, class of contact, action)
visited = np.abs(table).sum(axis=2) > 0
greedy = np.where(visited, table.argmax(axis=2), -1)
rows = np.flatnonzero(visited.any(axis=1))
fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), layout="constrained", width_ratios=[1, 1.4])
ax = axes[0]
cmap = plt.get_cmap("tab10", len(navmem.ACTIONS)).with_extremes(under="white")
ax.imshow(greedy[rows], cmap=cmap, vmin=0, vmax=len(navmem.ACTIONS) - 1, aspect="auto", interpolation="nearest")
ax.set_xticks(range(len(navmem.CONTACT_CLASSES)),
              [f"{k}\n{v}" for k, v in navmem.CONTACT_CLASSES.items()], fontsize=8)
ax.set_yticks(range(len(rows)), [f"{v} ({'nmf'[v // 9]}{'nmf'[v // 3 % 3]}{'nmf'[v % 3]})" for v in rows],
              fontsize=7)
ax.set_xlabel("class of contact")
ax.set_ylabel("class of view (left edge, centre, right edge: near, middle, far)")
for k, name in enumerate(navmem.ACTION_NAMES):
    ax.plot([], [], "s", color=cmap(k), ms=9, label=name)
ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), title="greedy action")
ax.set_title("the learned policy (white: never visited)", fontsize=10)
ax = axes[1]
ax.imshow(lab.top_view(paper, labels=False), extent=(0, paper.width, 0, paper.height))
rng = np.random.default_rng(7)
corridor = paper.region("6")
for _ in range(5):
    trace = Trace()
    start = navmem.entry_pose(world, corridor, "W", rng)
    world.reset(start)
    act = navmem.run_activation(world, cross, learner.q, trace, corridor, "W", "E", rng)
    path = np.array(trace.path)
    ax.plot(path[:, 0], path[:, 1], "o-", ms=3, lw=1.2, label=f"{act.outcome}, {act.steps} decisions")
ax.set_xlim(1.2, 5.6)
ax.set_ylim(3.5, 5.5)
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.legend(fontsize=8, loc="lower right")
ax.set_title("five test activations in corridor 6 (7 to the west, 5 to the east);\n"
             "a dot every time the behaviour looked (every 4 physics steps)", fontsize=10)
save(fig, "t06_policy.png")

# %% [markdown]
# ## What to take away
# - A behaviour's state is small: here 27 classes of view x 6 classes of
#   contact, of which a few dozen cells are ever visited.
# - The reward of the door travels back through the table by the Q update's
#   bootstrapping (`R + γ max Q(s')`), a little each transition; Dyna's
#   planning updates replay transitions so that it travels faster.
# - Early activations are mostly negative (walls, wrong exits); later ones
#   mostly positive, as in the paper's Figure 4.
#
# Try: `navmem.LearningSettings(planning_steps=0)` (plain Q-learning) in
# `train_behaviour(..., learning=...)` and compare the reward figures.

# %% [markdown]
# ## Exercises
#
# 1. Learn cross corridor with `navmem.LearningSettings(alpha=...)` 0.05, 0.2
#    and 0.5 for the same decisions, and compare the reward per activation
#    while learning. Which step size learns fastest, and which ends best?
# 2. Switch Dyna planning off (`planning_steps=0`) and on (5, 20): how many
#    decisions does each need until five test activations in a row succeed?
# 3. Learn under the paper's sparse rewards
#    (`navmem.BehaviourSettings(rewards="paper")`) instead of the default
#    ones: what changes in the table (`lab.plot_q_tables`), and why?
