# %% [markdown]
# # Tutorial 4: the Region Classifier
#
# The first half of the Processing Image Module says what the robot can
# tell of the region it enters: the "class of region". The paper's regions
# are "identical, except for a translation or a rotation", so no view says
# WHICH region it is: only how it opens, seen on entering, facing in
# (corridor, curve left or right, a three-way crossing entered by its stem or
# an arm, a four-way crossing). Where it is comes from memory (tutorial 11).
# The paper builds the classifier of eight LVQ2 networks in three layers
# (its Figure 2.1):
#
# - layer 1: six networks, one per camera and colour plane (left/right x
#   R/G/B), each reading 10x10 = 100 numbers;
# - layer 2: one network over what the six report;
# - layer 3: one network giving the class of region.
#
# This tutorial trains one on the paper's map with a small budget, follows
# one view through its layers, measures it against a plain
# nearest-neighbour baseline and looks at where it errs.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). The small budget
# (the default) samples 30 views a region (15 entry views a place);
# `NAVMEM_BUDGET=full` samples 150, as `navmem pim train` does.

# %%
import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import OUT, budget

# %% [markdown]
# ## Training
# `train_pim` samples labelled views where the coordinator will ask for the
# class of region: just past a border, facing in, a few in every place
# (region, side entered by), each image spoiled with sensor noise
# (`make_entry_views`). It trains the Region Classifier on them, and the
# View Classifier (tutorial 5) on views anywhere.

# %%
data = budget(small=lab.PIMDataSettings(per_region=30, test_per_region=10), full=lab.PIMDataSettings(),
              test=lab.PIMDataSettings(per_region=10, val_per_region=4, test_per_region=4))
pim = lab.train_pim("paper", seed=0, data=data, progress=print)
print(pim)
print(pim.region)
print(f"classes of region: {', '.join(pim.classes)}")
print(f"rendering took {pim.timings['data']:.1f} s, fitting {pim.timings['fit']:.1f} s")

# %% [markdown]
# ## One view through the three layers
# Every layer-1 network is a grid with one row of prototypes per class of
# region: the row of its winner node is that network's own guess. Six
# guesses, often different: one colour plane alone is a weak witness. Here
# the robot has just entered the four-way crossing 5 from the south.

# %%
paper = pim.map
world = navmem.World(paper, pose=(4.5, 3.8, np.pi / 2))     # 0.2 m inside crossing 5, facing north
truth = navmem.class_of_region(paper, world.region, "S")
view = world.see()
images = np.stack([pim.cameras.reduce(view.left), pim.cameras.reduce(view.right)])[None]
planes = navmem.image_planes(images)                        # RGB splitting: six (1, 100) arrays
label = lambda k: pim.classes[int(k)]
right = 0
for net, X, name in zip(pim.region.layer1, planes, navmem.PLANE_NAMES):
    row, col = net.winner_coords(X)[0]
    guess = label(net.predict(X)[0])
    right += guess == truth
    print(f"layer 1, {name:11s}: winner node ({row:.0f}, {col:.0f}) -> {guess}")
print(f"{right} of the 6 networks name the true class, {truth!r}")

# %% [markdown]
# The paper passes on the *coordinates* of the six winners. navmem's
# default passes more: each network's distance to the nearest prototype of
# every class (6 x 7 numbers), which holds the winner and how sure each
# network is of every other class (`RegionSettings.layer2_input`; we
# compare both below). Layer 3 relabels layer 2's winner node.

# %%
layer2_input = np.concatenate([net.class_distances(X) for net, X in zip(pim.region.layer1, planes)], axis=1)
print("layer 2 reads", layer2_input.shape[1], "numbers")
node = pim.region.layer2.winner_coords(layer2_input)
region = pim.region.layer3.predict(node)[0]
print(f"layer 2 winner node {node[0].tolist()} -> layer 3: class of region {label(region)!r} (truly {truth!r})")
assert region == pim.region.predict(images)[0]

# %% [markdown]
# ## How good is it?
# `lab.evaluate_pim` (an experiment of the lab, not part of the paper's
# system) draws held-out entry views with another seed and classifies them
# with the Region Classifier and with a flat baseline: the class of the
# nearest training view over all 600 reduced pixels (1-NN).

# %%
result = lab.evaluate_pim(pim)
print(f"{result['n']} held-out entry views: Region Classifier {100 * result['class_of_region']:.1f}% right, "
      f"1-NN baseline {100 * result['baseline']:.1f}%")
for name, share in result["by_class"].items():
    print(f"  {name:26s} {100 * share:5.1f}%")
lab.plot_confusion(result, OUT / "t04_confusion.png")
print("wrote", OUT / "t04_confusion.png")

# %% [markdown]
# The confusion matrix puts the true class down and the answer across. A
# side opening is seen at the edge of the view, far ahead: a three-way
# crossing entered by an arm is most often taken for a corridor, a four-way
# for a three-way.
#
# ## What layer 1 learned
# Each tile of the next figure is one layer-1 prototype shown as the 10x10
# plane it stands for, a row of them per class. The cameras are level (on
# alike regions the floor's colour says nothing): the prototypes differ in
# where the walls end, left and right.

# %%
lab.plot_codebooks(pim, OUT / "t04_codebooks.png")
print("wrote", OUT / "t04_codebooks.png")

# %% [markdown]
# ## The paper's layer-2 input, and the painted map
# New entry views (a seed of our own) for a Region Classifier trained on the
# same views, whose layer 2 reads the paper's winner coordinates; and the
# same layout painted, a palette per region (`paper-painted`): there the
# colour tells the region, and the class of region includes the palette.

# %%
test = lab.make_entry_views(pim.cameras, data.test_per_region, np.random.default_rng(42), data)
ours = pim.region.predict(test.images)
nn = lab.nearest_neighbour_regions(*pim.baseline, test.images)
paper_way = navmem.RegionClassifier.fit(*pim.baseline, np.random.default_rng(0),
                                        navmem.RegionSettings(layer2_input="coords"))
theirs = paper_way.predict(test.images)
shares = {}
for name, guess in (("class distances (navmem)", ours), ("winner coordinates (paper)", theirs), ("1-NN", nn)):
    shares[name] = [np.mean(guess[test.place_class == c] == c) for c in range(len(pim.classes))]
    print(f"{name:27s} {100 * np.mean(guess == test.place_class):5.1f}% right")
painted = lab.train_pim("paper-painted", seed=0, data=data)
p_result = lab.evaluate_pim(painted)
print(f"painted map: {len(painted.classes)} classes of region, Region Classifier "
      f"{100 * p_result['class_of_region']:.1f}% right, 1-NN {100 * p_result['baseline']:.1f}%")

fig, ax = plt.subplots(figsize=(8, 4.6), layout="constrained")
x = np.arange(len(pim.classes))
for k, (name, values) in enumerate(shares.items()):
    ax.bar(x + (k - 1) * 0.27, 100 * np.array(values), 0.27, label=name)
ax.set_xticks(x, pim.classes, rotation=30, ha="right", fontsize=8)
ax.set_ylabel("entry views given the right class [%]")
ax.set_ylim(0, 100)
ax.legend(fontsize=8, loc="lower right")
ax.set_title(f"the class of region on the alike map, by class ({len(test)} new entry views)", fontsize=10)
fig.savefig(OUT / "t04_classes.png", dpi=110)
plt.close(fig)
print("wrote", OUT / "t04_classes.png")

# %% [markdown]
# ## What to take away
# - On alike regions a view tells how a region opens, not which region it
#   is: seven classes on the paper's map, against 18 regions.
# - Six weak witnesses (one colour plane of one camera each) make a
#   classifier much better than any of them; a flat nearest-neighbour search
#   over all pixels does about as well.
# - The paper's winner coordinates throw away much of what layer 1 knows.
# - On the painted map the colour gives the region away: the contrast the
#   paper's alike regions do not allow.
#
# The command line does the same: `navmem pim train -o pim.npz`, then
# `navmem pim eval pim.npz --plots plots/`.

# %% [markdown]
# ## Exercises
#
# 1. Train with `per_region` 10, 30 and 60 (`lab.PIMDataSettings`) and plot
#    the Region Classifier's accuracy against it. Where does more data stop
#    helping?
# 2. Which classes of region does the confusion matrix
#    (`pim.region_confusion()`) mix up most? Draw a view of each from
#    `lab.make_entry_views` and say what makes them alike.
# 3. Give layer 2 the paper's winner coordinates
#    (`navmem.RegionSettings(layer2_input="coords")`) on the painted map too:
#    is the gap between the two inputs the same as on the alike map?
