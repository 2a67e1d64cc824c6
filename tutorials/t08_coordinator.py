# %% [markdown]
# # Tutorial 8: the coordinator and a whole navigation task
#
# The paper's upper level "coordinates the behaviours of the lower level,
# establishing which kind of action must be executed in the current state".
# navmem's `Coordinator`:
#
# - knows the fifteen behaviours (found as plugins, tutorial 9) and a
#   learned Q-table for each (tutorial 6);
# - in every region, activates one of them for the class of region, the
#   side the robot came in by and the target region;
# - deactivates it when the region is left (or time runs out), rewards it,
#   and learns which behaviour to pick: an upper-level Q-table over
#   (region, entry side, target) x behaviour, updated by SMDP Q-learning;
# - starts from a priori knowledge: the map's shortest routes.
#
# This tutorial learns the fifteen behaviours with a small budget, sends
# the robot from region 1 to region 16, and watches the upper level learn
# a route on its own.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). The small budget
# learns each behaviour for 1,500 decisions (about 10 s in all);
# `NAVMEM_BUDGET=full` for the paper's 10,000 (about a minute). The tables
# are saved in the output folder as checkpoints: run again and they load
# (or resume, from small to full).

# %%
import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import OUT, budget, save

ITERATIONS, TASKS = budget(small=(1_500, 20), full=(10_000, 50), test=(300, 4))
LESSONS, EXAMS = budget(small=(30, 10), full=(30, 10), test=(6, 3))

# %% [markdown]
# ## A priori knowledge: the region graph
# The map says which regions are neighbours; a breadth-first search gives
# the shortest route between any two.

# %%
paper = navmem.load_map("paper")
print("neighbours of the four-way crossing 5:", paper.region_graph()["5"])
route = paper.route("1", "16")
print("a shortest route 1 -> 16:", " ".join(route), f"({len(route) - 1} region changes; there are others as short)")

# %% [markdown]
# ## The lower level: fifteen behaviours (and turn_back, for maps with dead ends)
# Each learns alone, from random scenarios of its region kind.

# %%
registry = navmem.behaviour_registry()
tables = OUT / "t08_tables"
tables.mkdir(exist_ok=True)
learners = {}
for b in (b for b in registry if navmem.scenarios(paper, b)):     # turn_back needs a dead end: none here
    learners[b.name] = lab.train_with_checkpoint("paper", b, ITERATIONS, seed=0, checkpoint=tables / f"{b.name}.npz")
    late = learners[b.name].history[-20:]
    good = sum(a.outcome in navmem.SUCCESS_OUTCOMES for a in late)
    print(f"{b.name:30s} {'at sight' if b.at_sight else 'blind':8s} {len(learners[b.name].history):4d} activations, "
          f"{good}/{len(late)} of the last right")

# %% [markdown]
# ## The coordinator
# Its upper-level table starts at 0, except for the behaviour that follows
# the shortest route, which starts at `CoordinatorSettings.prior` (5). In
# the four-way crossing, coming in by the west, the three crossing
# behaviours lead north, south and east:

# %%
perceive = navmem.GroundTruthPerception()
coordinator = navmem.Coordinator(paper, learners, perceive, seed=0)
print(coordinator)
five, sixteen = paper.region("5"), paper.region("16")
for k, b, exit in coordinator.choices(five, "W"):
    value = coordinator.q[five.index, "NESW".index("W"), sixteen.index, k]
    print(f"  {b.name:18s} -> out by {exit} into region {paper.neighbours(five)[exit].label:2s}: "
          f"upper Q for target 16 = {value}")

# %% [markdown]
# ## A whole navigation task
# From just inside region 1 to region 16. The coordinator believes the
# class of region it is given (here the ground truth) and the side it came
# in by; it activates the best behaviour for them, runs it until the region
# is left, and so on. A robot touching a wall in a curve or a crossing gets
# that region's go-away behaviour first.
#
# To draw the path we wrap the perception so that it notes the robot's
# position whenever a behaviour looks.

# %%
class Trace(navmem.GroundTruthPerception):
    """The ground truth perception, noting the robot's position whenever it is asked."""

    def __init__(self):
        super().__init__()
        self.path = []

    def __call__(self, world):
        self.path.append(world.pose[:2])
        return super().__call__(world)

    def region_of(self, world):
        self.path.append(world.pose[:2])
        return super().region_of(world)


trace = Trace()
coordinator.perceive = trace
task = coordinator.navigate(start="1", target="16", rng=np.random.default_rng(1))
print(task)
print(f"reached the target: {task.success}; {task.activations} activations, {task.regions} region changes, "
      f"{task.steps} physics steps ({task.steps * 0.1:.0f} s), {task.contacts} decisions touching a wall")
print("behaviours activated:", " -> ".join(task.route))
lab.plot_view(coordinator.world, OUT / "t08_task.png", trajectory=trace.path,
              title=f"navigation task 1 -> 16: {'reached' if task.success else 'failed'} in "
                    f"{task.activations} activations (blue: the path)")
print("wrote", OUT / "t08_task.png")

# %% [markdown]
# ## Many tasks
# Random starts and targets, the coordinator following what it knows.

# %%
coordinator.perceive = perceive
rng = np.random.default_rng(2)
tasks = [coordinator.navigate(rng=rng) for _ in range(TASKS)]
ok = [t for t in tasks if t.success]
print(f"{len(ok)}/{len(tasks)} tasks reached their target; in those, "
      f"{np.mean([t.activations for t in ok]):.1f} activations and "
      f"{sum(t.contacts for t in ok) / max(1, sum(t.regions for t in ok)):.2f} contacts per region crossed")

# %% [markdown]
# ## The SMDP update
# A behaviour is an action of the upper level that lasts k decisions. After
# it, the upper level updates its table with the rewards r_1 ... r_k of
# those decisions and discounts what follows by γ^k, not γ:
#
#     Q(s, o) <- Q(s, o) + α [Σ_{i<k} γ^i r_{i+1} + γ^k max_o' Q(s', o') - Q(s, o)]
#
# By hand, for a 7-decision activation whose only reward comes at its end:

# %%
q_upper = np.zeros((2, 3))
q_upper[1] = [0.0, 4.0, 1.0]                     # the values of the next state s'
rewards = [0.0] * 6 + [1.0]
g = coordinator.settings.gamma
new = navmem.smdp_update(q_upper, 0, 2, rewards, 1, alpha=0.45, gamma=g)
by_hand = 0.45 * (g ** 6 * 1.0 + g ** 7 * 4.0)
print(f"gamma = {g}, k = {len(rewards)}: new Q(s, o) = {new:.4f} (by hand {by_hand:.4f})")

# %% [markdown]
# ## Learning the upper level without a priori knowledge
# A coordinator whose table starts at zero everywhere (`prior=0`) does not
# know where any behaviour leads. Send it from corridor 6 to corridor 12
# thirty times, learning (`learn=True`, exploring 10% of the time): the
# right behaviour at the four-way crossing 5 (straight on, eastwards) soon
# stands out. Each task starts at either end of corridor 6: in by its west
# end, two activations can do (6, then 5); in by its east end, the robot
# first crosses into region 7 and must find its way round.

# %%
blank = navmem.Coordinator(paper, learners, perceive, seed=0,
                           settings=navmem.CoordinatorSettings(prior=0.0, max_activations=15))
rng = np.random.default_rng(3)
lessons = [blank.navigate(start="6", target="12", learn=True, rng=rng) for _ in range(LESSONS)]
print("activations per task:", [t.activations for t in lessons])
twelve = paper.region("12")
for k, b, exit in blank.choices(five, "W"):
    print(f"  {b.name:18s} (out by {exit}): upper Q for target 12 = "
          f"{blank.q[five.index, 'NESW'.index('W'), twelve.index, k]:+.2f}")

for name, c in (("learned from scratch", blank), ("a priori routes", coordinator)):
    rng = np.random.default_rng(4)                  # the same starts for both
    exams = [c.navigate(start="6", target="12", rng=rng) for _ in range(EXAMS)]
    print(f"testing, {name:20s}: {sum(t.success for t in exams)}/{EXAMS} reached corridor 12, "
          f"activations {[t.activations for t in exams]}")

fig, ax = plt.subplots(figsize=(8, 3.6), layout="constrained")
n = np.arange(1, len(lessons) + 1)
ax.bar(n, [t.activations for t in lessons], color=["tab:green" if t.success else "tab:red" for t in lessons])
ax.plot([], [], "s", color="tab:green", label="reached corridor 12")
ax.plot([], [], "s", color="tab:red", label="gave up after 15 activations")
ax.axhline(len(paper.route("6", "12")) - 1, color="k", lw=0.8, ls="--", label="the shortest route (2 regions)")
ax.set_xlabel("task (corridor 6 to corridor 12, learning as it goes)")
ax.set_ylabel("behaviours activated")
ax.legend(fontsize=8)
ax.set_title("the upper level learning from scratch (no a priori routes), by SMDP Q-learning", fontsize=10)
save(fig, "t08_upper_learning.png")

# %% [markdown]
# ## Seeing through the cameras
# Everything above used the ground truth for the class of region and the
# class of view. With a trained Processing Image Module (tutorials 4 and
# 5) the coordinator can see through the cameras instead; the behaviours
# must then learn with the module's classes of view:
#
# ```python
# pim = lab.train_pim("paper", seed=0)
# learn_with = navmem.PIMPerception(pim, region="truth", view="truth")   # fast: true depth, PIM's classes
# learners = {b.name: navmem.train_behaviour("paper", b, 10_000, learn_with) for b in registry}
# eyes = navmem.PIMPerception(pim, region="pim", view="cameras")          # both classes from the cameras
# coordinator = navmem.Coordinator(paper, learners, eyes, seed=0)
# coordinator.navigate(known=False)        # an unknown start: the class of region from the cameras
# ```
#
# `navmem reproduce` (in Python `lab.reproduce`, an experiment of the lab)
# runs this whole experiment and writes a report.
#
# ## What to take away
# - The coordinator chooses among behaviours, each a whole policy lasting
#   many decisions: the upper level is a semi-Markov decision problem, and
#   its update discounts by γ^k.
# - A priori knowledge (the routes) gives it a good start; without it the
#   upper level learns the route from its own rewards.

# %% [markdown]
# ## Exercises
#
# 1. Send the coordinator from corridor 6 to corridor 12 with
#    `navmem.CoordinatorSettings(epsilon=...)` 0.0, 0.1 and 0.3 while it
#    learns from scratch. Which finds the route in the fewest tasks?
# 2. Lower the behaviours' learning budget (ITERATIONS) to 300: which
#    behaviour fails first, and how does the coordinator's success change
#    with it?
# 3. Compute by hand one SMDP update (`navmem.smdp_update`) for an activation
#    of 20 decisions with reward 10 and gamma 0.9, and check it against the
#    coordinator's table after one task.
