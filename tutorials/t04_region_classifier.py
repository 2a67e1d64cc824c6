# %% [markdown]
# # Tutorial 4: the Region Classifier
#
# The first half of the Processing Image Module says *which region* the
# robot is in: the "class of region". The paper builds it of eight LVQ2
# networks in three layers (its Figure 2.1):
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
# (the default) samples 30 training views a region; `NAVMEM_BUDGET=full`
# samples 150, as `navmem pim train` does (about 15 s more).

# %%
import dataclasses
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

here = Path(__file__).parent if "__file__" in globals() else Path.cwd()
OUT = Path(os.environ.get("NAVMEM_OUT") or here / "output")
OUT.mkdir(parents=True, exist_ok=True)
BUDGET = os.environ.get("NAVMEM_BUDGET", "small")
if BUDGET not in ("small", "full"):
    raise SystemExit(f"NAVMEM_BUDGET={BUDGET!r}: use 'small' (the default) or 'full'")
FULL = BUDGET == "full"


def save(fig, name):
    """Write a figure next to the others and close it."""
    fig.savefig(OUT / name, dpi=110)
    plt.close(fig)
    print("wrote", OUT / name)


# %% [markdown]
# ## Training
# `train_pim` samples labelled views in every region (the paper's
# "supervised learning of some paths"): poses facing out through one of the
# region's openings, as on a path, each image spoiled with sensor noise. It
# then trains the Region Classifier and the View Classifier (tutorial 5).

# %%
data = navmem.PIMDataSettings() if FULL else navmem.PIMDataSettings(per_region=30, test_per_region=15)
pim = navmem.train_pim("paper", seed=0, data=data, progress=print)
print(pim)
print(pim.region)
print(f"{data.per_region} views a region; rendering took {pim.timings['data']:.1f} s, "
      f"fitting {pim.timings['fit']:.1f} s")

# %% [markdown]
# ## One view through the three layers
# Every layer-1 network is a grid with one row of prototypes per region:
# the row of its winner node is that network's own guess of the region.
# Six guesses, often different: one colour plane alone is a weak witness.
# Here the robot stands in the four-way crossing 5, looking north.

# %%
paper = pim.map
world = navmem.World(paper, pose=(4.5, 3.9, np.pi / 2))        # the four-way crossing 5, facing north
view = world.see()
images = np.stack([pim.cameras.reduce(view.left), pim.cameras.reduce(view.right)])[None]
planes = navmem.image_planes(images)                        # RGB splitting: six (1, 100) arrays
label = lambda k: paper.regions[int(k)].label
right = 0
for net, X, name in zip(pim.region.layer1, planes, navmem.PLANE_NAMES):
    row, col = net.winner_coords(X)[0]
    guess = label(net.predict(X)[0])
    right += guess == world.region.label
    print(f"layer 1, {name:11s}: winner node ({row:.0f}, {col:.0f}) -> region {guess}")
print(f"{right} of the 6 networks name the true region, {world.region.label}")

# %% [markdown]
# The paper passes on the *coordinates* of the six winners. navmem's
# default passes more: each network's distance to the nearest prototype of
# every region (6 x 18 numbers), which holds the winner and how sure each
# network is of every other region (`RegionSettings.layer2_input`; we
# compare both below). Layer 3 relabels layer 2's winner node. Even when
# few of the six witnesses are right on their own, how near each came to
# every region can still point to the right one.

# %%
layer2_input = np.concatenate([net.class_distances(X) for net, X in zip(pim.region.layer1, planes)], axis=1)
print("layer 2 reads", layer2_input.shape[1], "numbers")
node = pim.region.layer2.winner_coords(layer2_input)
region = pim.region.layer3.predict(node)[0]
print(f"layer 2 winner node {node[0].tolist()} -> layer 3: class of region {label(region)} "
      f"(the robot is in region {world.region.label})")
assert region == pim.region.predict(images)[0]

# %% [markdown]
# ## How good is it?
# `lab.evaluate_pim` (an experiment of the lab, not part of the paper's
# system) draws held-out views with another seed and classifies
# them with the Region Classifier and with a flat baseline: the region of
# the nearest training view over all 600 reduced pixels (1-NN). Its views
# keep the robot's whole body inside the region they are labelled with
# (`PIMDataSettings.margin`, 0.15 m); it also draws views anywhere, the body
# across a border too, where a robot facing the border from very near sees
# only the next region.

# %%
result = lab.evaluate_pim(pim)
print(f"{result['n']} held-out views inside their regions, {result['n_all']} anywhere")
print(f"{'':26s} {'region label':>13s} {'region kind':>12s} {'label, anywhere':>16s}")
for name, key in (("Region Classifier", "region"), ("1-NN baseline", "baseline")):
    print(f"{name:26s} {100 * result[key + '_label']:12.1f}% {100 * result[key + '_kind']:11.1f}% "
          f"{100 * result[key + '_label_all']:15.1f}%")
lab.plot_confusion(result, OUT / "t04_confusion.png")
print("wrote", OUT / "t04_confusion.png")

# %% [markdown]
# The confusion matrix puts the true region down and the answer across:
# most errors sit beside the diagonal, between neighbours.
#
# ## What layer 1 learned
# Each tile of the next figure is one layer-1 prototype shown as the 10x10
# plane it stands for, a row of them per region. The cameras look down at
# the floor ahead, tinted with the region's palette, so each plane's
# prototypes differ mostly by the brightness of their lower rows.

# %%
lab.plot_codebooks(pim, OUT / "t04_codebooks.png")
print("wrote", OUT / "t04_codebooks.png")

# %% [markdown]
# ## Errors near the borders, and the paper's layer-2 input
# New test views (a seed of our own, drawn anywhere: margin 0) tell how
# right each classifier is as a function of the distance to the border the
# robot faces. On the same
# views: a Region Classifier trained on the same training views, but whose
# layer 2 reads the paper's winner coordinates.

# %%
test = navmem.make_view_data(pim.cameras, data.test_per_region, np.random.default_rng(42),
                             dataclasses.replace(data, margin=0.0))
ours = pim.region.predict(test.images)
nn = lab.nearest_neighbour_regions(*pim.baseline, test.images)
paper_way = navmem.RegionClassifier.fit(*pim.baseline, np.random.default_rng(0),
                                        navmem.RegionSettings(layer2_input="coords"))
theirs = paper_way.predict(test.images)
for name, guess in (("class distances (navmem)", ours), ("winner coordinates (paper)", theirs), ("1-NN", nn)):
    print(f"{name:27s} {100 * np.mean(guess == test.region):5.1f}% right")

edges = np.array([0.0, 0.1, 0.2, 0.3, 0.5, 1.0, 2.6])
which = np.digitize(np.minimum(test.border, 2.59), edges) - 1
fig, ax = plt.subplots(figsize=(7.5, 4.6), layout="constrained")
centres = (edges[:-1] + edges[1:]) / 2
for name, guess, style in (("Region Classifier (class distances)", ours, "o-"),
                           ("Region Classifier (paper's winner coordinates)", theirs, "s--"),
                           ("1-NN baseline", nn, "^:")):
    right = [np.mean(guess[which == b] == test.region[which == b]) for b in range(len(centres))]
    ax.plot(centres, 100 * np.array(right), style, label=name)
counts = np.bincount(which, minlength=len(centres))
for k, (c, n) in enumerate(zip(centres, counts)):
    ax.text(c, 95 - 6 * (k % 2), f"{n} views", ha="center", fontsize=7, color="0.4")
ax.set_xlabel("distance from the robot to the border of its region it faces [m]")
ax.set_ylabel("views given the right class of region [%]")
ax.set_ylim(0, 100)
ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
ax.set_title(f"where the Region Classifier errs: near the border it faces ({len(test)} new views)", fontsize=10)
fig.savefig(OUT / "t04_border.png", dpi=110)
plt.close(fig)
print("wrote", OUT / "t04_border.png")

# %% [markdown]
# ## What to take away
# - Six weak witnesses (one colour plane of one camera each) make a
#   classifier much better than any of them; but on this map a flat
#   nearest-neighbour search over all pixels does as well or better.
# - Most errors are views within 0.2 m of a border, looking into the next
#   region: the cameras' nearest floor is 0.1 m ahead.
# - The paper's winner coordinates throw away most of what layer 1 knows:
#   a winner's row number says which region, but near row numbers are not
#   alike regions, so layer 2 cannot generalise over them.
#
# The command line does the same: `navmem pim train -o pim.npz`, then
# `navmem pim eval pim.npz --plots plots/`.
