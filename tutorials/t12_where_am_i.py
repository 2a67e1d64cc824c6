# %% [markdown]
# # Tutorial 12: where am I? The belief over places
#
# The paper's environment "can be divided in identical regions, except for a
# translation or a rotation", and its robot must go "from an unknown region to
# any known region". On the alike map `paper` one look never tells the robot
# WHICH region it is in: only what the region looks like from where it enters
# it, facing in: its "class of region" (is it open straight on, to the left,
# to the right?). A memory of what it saw and how it moved does tell it.
#
# navmem's coordinator keeps that memory as a belief: a probability for every
# place (region, side entered by), updated after every activation by a
# discrete Bayes filter:
#
# - predict: the robot left by a side (it knows its heading): every place
#   moves across that side, and a place where that side is a wall is ruled out;
# - update: multiply by the chance of the class of region seen, in each place,
#   and normalise.
#
# This tutorial runs the filter by hand on a path, then watches the
# coordinator localise a robot that starts nowhere in particular, with a
# picture of the map shaded by the belief after each crossing.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). It uses the bundled
# robot (its image module learns again, about 15 s); `NAVMEM_BUDGET=full`
# runs more tasks.

# %%
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import budget, save

TASKS = budget(small=3, full=30, test=1)

# %% [markdown]
# ## Places and their classes of region
# A place is a region and the side the robot came in by. The paper's map has
# 18 regions and 40 places, but only seven classes of region: what a robot
# can tell on entering.

# %%
paper = navmem.load_map("paper")
where = navmem.places(paper)
classes = navmem.classes_of_region(paper)
print(f"{len(paper.regions)} regions, {len(where)} places, {len(classes)} classes of region: {', '.join(classes)}")
for place in [("9", "S"), ("9", "E"), ("7", "E"), ("5", "W")]:
    print(f"  entering region {place[0]} by its {place[1]} side, the robot sees: "
          f"{navmem.class_of_region(paper, *place)}")

# %% [markdown]
# ## The filter by hand
# Perfect percepts first (the confusion matrix of a reader that never errs,
# floored at 2% here, the coordinator floors at 0.5%: a misread must never
# make the true place impossible). The
# robot starts in region 18, having come in from the south, and does not know
# it: the belief is uniform. It has no compass: it knows only which way it
# left each region relative to facing in (its odometry tells it), here
# straight on three times, then right, then straight on.

# %%
place_class = [classes.index(navmem.class_of_region(paper, *x)) for x in where]
L = navmem.observation_model(np.eye(len(classes)) * 100, place_class, floor=0.02)
belief = navmem.start_belief(paper)                       # uniform: nothing known
table = navmem.place_moves(paper)            # the place each place leads to by each exit (-1: a wall)


def transition(exit):
    """The predict step's matrix T[j, i] = P(place j | place i, left by `exit`): 1 across that exit."""
    T, column = np.zeros((len(where), len(where))), table[:, navmem.RELATIVE_EXITS.index(exit)]
    T[column[column >= 0], np.flatnonzero(column >= 0)] = 1.0
    return T


true = ("18", "S")
belief = navmem.belief_update(belief, L[place_class[where.index(true)]])
beliefs, truths, titles = [belief], [true[0]], ["at the start"]
for exit in ("straight", "straight", "straight", "right", "straight"):
    side = navmem.exit_side(true[1], exit)                 # the side that is, which only the simulator knows
    across = paper.neighbours(true[0])[side]
    true = (across.label, navmem.OPPOSITE_SIDE[side])
    belief = navmem.belief_predict(belief, transition(exit))          # moved: left by `exit`
    seen = place_class[where.index(true)]
    belief = navmem.belief_update(belief, L[seen])                                # looked
    beliefs.append(belief)
    truths.append(true[0])
    titles.append(f"went {exit}, saw {classes[seen]}")
    best = where[int(np.argmax(belief))]
    print(f"went {exit}: saw {classes[seen]!r}; most likely {best} with {belief.max():.2f} (truly {true})")
save(lab.plot_belief_steps(paper, beliefs, truths, titles), "t12_belief_by_hand.png")

# %% [markdown]
# ## Which move tells most?
# While the belief is spread, a move is worth what it tells. After the first
# look (the belief `beliefs[0]`), each way out is scored by the entropy the
# belief is expected to keep after crossing it and looking again
# (`navmem.expected_entropy`): the coordinator, while it is not yet certain,
# runs the behaviour whose exit scores least (`navmem.information_move`,
# `CoordinatorSettings.seek`).

# %%
print(f"entropy after the first look: {navmem.belief_entropy(beliefs[0]):.2f} bits")
moves = {exit: table[:, k] for k, exit in enumerate(navmem.RELATIVE_EXITS)}
for exit, across in moves.items():
    print(f"  go {exit}: expected entropy after the crossing {navmem.expected_entropy(beliefs[0], across, L):.2f} bits")
print("the information move:", navmem.information_move(beliefs[0], moves, L))

# %% [markdown]
# How many crossings does the map itself need? `navmem aliasing --upper`
# answers for every start, with perfect percepts, by an exhaustive search over
# the sets of places the robot may be in: for a robot that knew the truth and
# chose its moves by it (a lower bound), and for the best robot that does not
# (its worst case: "the map's minimum"), without a compass and with one. A map
# with symmetric places has starts no percepts and moves can ever tell apart:
# they need a landmark.

# %%
told = lab.localisation_crossings(paper)          # a policy that knows where it is: a lower bound
need = lab.map_minimum(paper)                     # the best that does not, worst case
print(f"from ('18', 'S'): {told[('18', 'S')]} crossings knowing the truth, {need[('18', 'S')]} not knowing it; "
      f"over all starts {min(need.values())} to {max(need.values())}")
twins = navmem.parse_map("┌┐┌┐\n└┘└┘\n\npalettes:\n* sand\n", name="twins")
print(lab.upper_aliasing(twins)["verdict"])

# %% [markdown]
# ## The robot localises itself
# Now the bundled robot, its class of region from the Region Classifier (its
# measured confusion is the filter's observation model), its class of view
# from the cameras. The coordinator runs a behaviour of the most likely place
# (while it is not certain, the one of the information move); after each
# activation it predicts and updates. It reads the class of region squared
# up: past a border it spins in place to face straight in from the side it
# crossed, and looks once (`CoordinatorSettings.region_look`; at an unknown
# start it faces the nearest wall axis first, `face_in`). We record
# the belief after every crossing.

# %%
pim, learners = lab.load_robot(lab.bundled_robot("paper"))
confusion = pim.region_confusion()
print(f"Region Classifier on validation entry views: {np.trace(confusion) / confusion.sum():.1%} right")
coordinator = navmem.Coordinator(paper, learners, navmem.PIMPerception(pim, region="pim", view="cameras"), seed=2)
steps = []


def watch(world, moment):
    """After every decision: note the belief once a new region has been entered (from the next activation)."""
    if moment.ended and moment.decision == 1:
        steps.append((coordinator.belief.p.copy(), world.region.label))


task = coordinator.navigate("18", "16", known=False, entry="S", watch=watch)
steps.append((coordinator.belief.p.copy(), coordinator.world.region.label))
print(f"from region 18 to 16, start unknown: {'reached' if task.success else 'failed'} in {task.activations} "
      f"activations; certain and right after {task.localised} crossings")
shown = steps[:8]
save(lab.plot_belief_steps(paper, [b for b, _ in shown], [r for _, r in shown],
                           [f"activation {k + 1}" for k in range(len(shown))]), "t12_belief_robot.png")

# %% [markdown]
# ## Known and unknown starts
# A known start is certain from the first step; an unknown one pays a few
# crossings to localise. The painted map tells most places at once.

# %%
for name in ("paper", "paper-painted"):
    c = navmem.Coordinator(name, learners, navmem.PIMPerception(pim, region="truth", view="cameras"), seed=3)
    for known in (True, False):
        tasks = [c.navigate(known=known) for _ in range(TASKS)]
        done = [t.localised for t in tasks if t.localised is not None]
        print(f"map {name}, {'known' if known else 'unknown'} start (true class of region): "
              f"{sum(t.success for t in tasks)}/{TASKS} reached, "
              f"{np.mean([t.activations for t in tasks]):.1f} activations a task, "
              f"certain after {np.median(done) if done else float('nan'):g} crossings (median)")

# %% [markdown]
# ## Exercises
#
# 1. Run the filter by hand from another start, region 9 entered from the
#    south: after how many crossings is the belief certain? Compare with
#    `lab.localisation_crossings(paper)[("9", "S")]`.
# 2. Make the reader worse: a confusion matrix with 20% of every class spread
#    over the others (`navmem.observation_model`). How many more crossings
#    does localising need, and does the belief ever become certain of a wrong
#    place?
# 3. Write `belief_update` yourself from its docstring's formula and check it
#    against navmem's on the belief above (the belief-update sheet of the
#    guide grades exactly that).
