# %% [markdown]
# # Tutorial 7: why memory
#
# In a curve the robot navigates "blindly": it feels the walls through its
# contact sensors and nothing else. That makes the world *partially
# observable*: different situations produce the same observation, and a
# purely reactive policy must act the same in all of them. The paper's way
# out is a memory:
#
# > a real scalar number initialised to zero at the beginning of each
# > behaviour and defined "turned angle". When the agent turns around its
# > rotational axes, the turned angle is updated with the rotational angle
# > due to the action ... we subdivided the 360-degree angle into an equal
# > numbers of arcs.
#
# This tutorial learns "turn right in a curve" twice: with the turned angle
# binned into 8 arcs of 45 degrees, and with 1 arc (no memory at all), and
# compares them.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). The small budget
# learns 3 seeds for 3,000 decisions each; `NAVMEM_BUDGET=full` 5 seeds for
# the paper's 10,000 (`navmem ablate memory` does the same for both curves).

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import budget, save

SEEDS, ITERATIONS, TESTS = budget(small=(3, 3_000, 30), full=(5, 10_000, 40), test=(2, 600, 10))

# %% [markdown]
# ## A blind behaviour
# "Turn right" reads the class of contact and the class of turned angle,
# no class of view. Its Q-table has 6 classes of contact times `arcs`
# classes of turned angle.

# %%
registry = navmem.behaviour_registry()
turn = registry["curve_turn_right"]
print(turn, turn.inputs)
for arcs in (8, 1):
    print(f"arcs = {arcs}: Q-table {navmem.new_q_table(turn, 27, arcs).shape} "
          "(view, contact, turned angle, action)")

# %% [markdown]
# ## The turned angle and its classes
# The memory adds up every step's rotation (left turns positive) and
# reports which of `arcs` equal arcs of 360 degrees holds it. Angles wrap
# round: a small right turn, between -45 and 0 degrees, is class 7 of 8;
# a quarter turn to the right, -90 to -45 degrees, class 6.

# %%
memory = navmem.TurnedAngle(arcs=8)
world = navmem.World("paper", pose=(0.9, 0.9, 0.0))
for k in range(1, 15):
    cls = memory.update(world.step("spin_right").rotation)
    if k % 2 == 0:
        print(f"after {k:2d} right spins: {math.degrees(memory.angle):7.1f} degrees, class {cls}")
print("with one arc every angle is class", navmem.turned_angle_class(memory.angle, 1))

# %% [markdown]
# ## Aliasing
# Without memory, a robot that has just come into the curve and one that
# has already turned and faces the exit both feel nothing: the same state,
# `(no contact)`. Whatever its table says for that state, it does in both
# places. "Forward" drives it into the outer wall; "turn" keeps it turning
# once it faces the exit. With the turned angle the two are different
# states: class 0 (not turned yet) and class 6 (a quarter turn to the
# right).
#
# ## Learning with and without memory
# Same behaviour, same seeds, same budget; only `BehaviourSettings(arcs=...)`
# differs.

# %%
variants = {"memory: 8 arcs": navmem.BehaviourSettings(arcs=8), "no memory: 1 arc": navmem.BehaviourSettings(arcs=1)}
results, learners = {}, {}
for name, settings in variants.items():
    rates = []
    for seed in range(SEEDS):
        learner = navmem.train_behaviour("paper", turn, ITERATIONS, seed=seed, settings=settings)
        tests = learner.test(TESTS, seed=100 + seed)
        rates.append(np.mean([a.outcome == "right_region" for a in tests]))
        learners.setdefault(name, learner)                 # keep seed 0 to look at
    results[name] = np.array(rates)
    print(f"{name:16s}: right region in {100 * results[name].mean():5.1f}% of test activations "
          f"(seeds: {', '.join(f'{100 * r:.0f}%' for r in rates)})")

# %% [markdown]
# What did each learn for "no contact"? With memory, one greedy action per
# class of turned angle; without, one action for everything.

# %%
none = navmem.NO_CONTACT - navmem.NO_CONTACT                # the table's index of "no contact"
for name, learner in learners.items():
    table = learner.q[0, none]                             # (turned angle, action)
    picks = [navmem.ACTION_NAMES[int(np.argmax(v))] if v.any() else "-" for v in table]
    print(f"{name:16s} no contact ->", ", ".join(f"class {k}: {p}" for k, p in enumerate(picks)))

# %% [markdown]
# ## Watching it
# A test activation of each variant through the same curve, from the same
# start. A blind behaviour asks its perception only for the region
# (`region_of`), every 4 physics steps (0.4 s); we wrap it to note the pose
# each time, which also gives the turned angle: the heading's change since
# the start. (A decision holds its action for up to 4 such chunks while the
# state stays the same.)

# %%
class Trace(navmem.GroundTruthPerception):
    """The ground truth perception, noting the robot's pose whenever a behaviour looks."""

    def __init__(self):
        super().__init__()
        self.poses = []

    def __call__(self, world):
        self.poses.append(world.pose)
        return super().__call__(world)

    def region_of(self, world):
        self.poses.append(world.pose)
        return super().region_of(world)


region, entry, exit = navmem.scenarios(learners["memory: 8 arcs"].world.map, turn)[0]
print(f"curve {region.label} ({region.openings}), in by {entry}, out by {exit}")
runs = {}
for name, learner in learners.items():
    w = navmem.World(learner.world.map)
    start = navmem.entry_pose(w, region, entry, np.random.default_rng(5))
    w.reset(start)
    trace = Trace()
    act = navmem.run_activation(w, turn, learner.q, trace, region, entry, exit, np.random.default_rng(5),
                                settings=variants[name])
    poses = np.array([start] + trace.poses)
    runs[name] = (poses, act)
    print(f"{name:16s}: {act.outcome} after {act.steps} decisions, {act.contacts} touching a wall")

fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), layout="constrained", width_ratios=[0.8, 1.2, 1.4])
ax = axes[0]
for k, rates in enumerate(results.values()):
    ax.bar(k, 100 * rates.mean(), color=["tab:green", "tab:gray"][k], width=0.6)
    ax.plot(np.full(len(rates), k) + np.linspace(-0.12, 0.12, len(rates)), 100 * rates, "ko", ms=4)
ax.set_xticks(range(len(results)), list(results))
ax.set_ylabel("test activations into the right region [%]")
ax.set_ylim(0, 105)
ax.set_title(f"turn right in a curve: {SEEDS} seeds (dots),\n{ITERATIONS} decisions of learning each", fontsize=10)
ax = axes[1]
m = learners["memory: 8 arcs"].world.map
ax.imshow(lab.top_view(m, labels=False), extent=(0, m.width, 0, m.height))
for (name, (poses, act)), colour in zip(runs.items(), ("tab:green", "k")):
    ax.plot(poses[:, 0], poses[:, 1], "o-", ms=3, color=colour, label=f"{name}: {act.outcome}")
cx, cy = region.centre
ax.set_xlim(max(0, cx - 1.6), min(m.width, cx + 1.6))
ax.set_ylim(max(0, cy - 1.4), min(m.height, cy + 1.4))
ax.legend(fontsize=8, loc="upper right")
ax.set_title(f"one test activation each in curve {region.label}, in by {entry}, out by {exit}\n"
             "(a dot every time the behaviour looked: every 4 physics steps)", fontsize=10)
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax = axes[2]
for (name, (poses, _)), colour in zip(runs.items(), ("tab:green", "k")):
    turned = np.degrees(np.unwrap(poses[:, 2]) - poses[0, 2])
    ax.plot(0.4 * np.arange(len(turned)), turned, "o-", ms=3, color=colour, label=name)
for edge in range(-360, 361, 45):
    ax.axhline(edge, color="0.8", lw=0.8, zorder=0)
ax.set_ylim(min(-135, ax.get_ylim()[0]), max(45, ax.get_ylim()[1]))
ax.set_xlabel("time since the activation began [s]")
ax.set_ylabel("turned angle [degrees]; grey lines: the 8 arcs")
ax.legend(fontsize=8)
ax.set_title("the turned angle during those activations", fontsize=10)
save(fig, "t07_memory.png")

# %% [markdown]
# ## What to take away
# - A blind robot's observation (the class of contact) is the same in
#   situations that need different actions: the state is hidden.
# - A memory of one number, reset at every activation, makes those
#   situations different states; the table can then act differently in
#   each. With 1 arc it cannot, and the behaviour mostly fails.
# - The paper's other claim, that blind behaviours learn more slowly than
#   those at sight, shows in the reward figures: compare tutorial 6's with
#   `lab.plot_activations(learners["memory: 8 arcs"].history, "fig8.png")`.

# %% [markdown]
# ## Exercises
#
# 1. Learn turn right with 2, 4, 8 and 16 arcs
#    (`navmem.BehaviourSettings(arcs=...)`). Plot the test success against
#    the number of arcs: is there a best one, and why does a very fine memory
#    learn slower?
# 2. Give turn right its eyes (`dataclasses.replace(b,
#    inputs=navmem.SIGHT_AND_MEMORY)`): does sight make the memory
#    unnecessary in a curve?
# 3. Find a situation in `lab.aliasing("paper")` where the same (class of
#    view, class of contact) needs two different actions, and show with a
#    recorded activation how the turned angle tells them apart.
