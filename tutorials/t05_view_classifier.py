# %% [markdown]
# # Tutorial 5: the View Classifier
#
# The class of region says where the robot is; it does not say how it
# stands there. The paper adds a second classifier (its Figure 2.2):
#
# > Inside the class of region using the stereo images we can compute the
# > distances profile. This is a features vector classified from a
# > Kohonen's non-supervised VQ ... These classes depend both on the
# > direction of the agent and on its distance from the wall.
#
# The output is the "class of view", an input of the behaviours that move
# "at sight". This tutorial checks the stereo profiles against the true
# depth, runs the Kohonen VQ update by hand, and maps the classes of view
# over the robot's heading and distance from the walls.
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`); `NAVMEM_BUDGET=full`
# samples more views (a few seconds more).

# %%
import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import OUT, budget, save

# %% [markdown]
# ## Stereo profiles against the true depth
# `make_view_data` samples views as the module learns from them and keeps,
# for each, the grey image rows that stereo matching reads (`strips`) and
# the renderer's true depth of every column. `distance_profiles` measures a
# profile of 8 band medians [m] from the strips; `true_profiles` gives the
# same 8 numbers from the true depth.

# %%
paper = navmem.load_map("paper")
cams = navmem.StereoCameras(paper)
s = cams.settings
views = lab.make_view_data(cams, budget(small=12, full=40, test=6), np.random.default_rng(0))
stereo = navmem.distance_profiles(views.strips, s.focal_px, s.baseline)
truth = navmem.true_profiles(views.depth)
error = np.abs(stereo - truth) / truth
print(views, "profiles", stereo.shape)
print(f"median relative error {100 * np.median(error):.1f}%; by band:", np.round(100 * np.median(error, axis=0), 1))
for lo, hi in ((0.0, 0.5), (0.5, 3.0), (3.0, 11.0)):
    pick = (truth >= lo) & (truth < hi)
    print(f"bands whose wall is {lo:g} to {hi:g} m away: median error {100 * np.median(error[pick]):.1f}% "
          f"({pick.sum()} bands)")

fig, axes = plt.subplots(1, 2, figsize=(11, 4.3), layout="constrained")
ax = axes[0]
ax.loglog(truth.ravel(), stereo.ravel(), ".", ms=3, alpha=0.5)
ax.plot([0.2, 10], [0.2, 10], "k--", lw=1, label="stereo = truth")
ax.set_xlabel("true band distance [m]")
ax.set_ylabel("stereo band distance [m]")
ax.set_title(f"{len(views)} views x 8 bands: stereo against truth", fontsize=10)
ax.legend(fontsize=8)
ax = axes[1]
bins = np.array([0.1, 0.5, 1, 2, 3, 5, 10.5])
which = np.digitize(truth.ravel(), bins) - 1
medians = [100 * np.median(error.ravel()[which == b]) for b in range(len(bins) - 1)]
ax.bar(range(len(medians)), medians, color="tab:blue")
ax.set_xticks(range(len(medians)), [f"{a:g}-{b:g}" for a, b in zip(bins[:-1], bins[1:])])
ax.set_xlabel("true distance [m]")
ax.set_ylabel("median relative error [%]")
ax.set_title("precise from 0.5 to 3 m; nearer than f·B/30 px = 0.29 m is out of\n"
             "reach, and a far wall moves only a pixel or two", fontsize=10)
save(fig, "t05_profiles.png")

# %% [markdown]
# ## The Kohonen VQ, one step at a time
# The VQ has K units, each a profile. A profile's class of view is its
# nearest unit. Learning is the running mean of what each unit wins:
#
#     c = argmin_k ||x - m_k||;  n_c <- n_c + 1;  m_c <- m_c + (x - m_c)/n_c
#
# (`vq_update`). No labels are used: the classes come from the data. The
# View Classifier quantises the *log* of the profile (10 cm matter near a
# wall, not far down a corridor), z-scored like LVQ inputs.

# %%
K = navmem.ViewSettings().n_classes
X = np.log(stereo)
mean, scale = navmem.fit_scaling(X)
Z = (X - mean) / scale
rng = np.random.default_rng(1)
units = Z[rng.choice(len(Z), K, replace=False)]        # units start on distinct samples
counts = np.ones(K, np.int64)                          # each unit's start counts as one sample
x = Z[0]
c = int(np.argmin(np.linalg.norm(units - x, axis=1)))
after, counts_after = navmem.vq_update(units, counts, x)
print(f"sample 0 is won by unit {c}; it moves 1/{counts_after[c]} of the way to the sample:")
print("  before", units[c].round(2), "\n  after ", after[c].round(2))
assert np.allclose(after[c], units[c] + (x - units[c]) / 2)

for epoch in range(5):                                 # five shuffled passes, as KohonenVQ.fit does
    counts = np.ones(K, np.int64)
    for n in rng.permutation(len(Z)):
        units, counts = navmem.vq_update(units, counts, Z[n])
    print(f"epoch {epoch + 1}: wins per unit {(counts - 1).tolist()}")

# %% [markdown]
# `ViewClassifier.fit` does exactly this on the training profiles of the
# module. From here on we use a whole Processing Image Module, trained with
# a small budget (tutorial 4).

# %%
pim = lab.train_pim("paper", seed=0, data=lab.PIMDataSettings(per_region=budget(small=20, full=60, test=8)))
print(pim.view, pim.view.vq)

# %% [markdown]
# ## Turning on the spot
# The class of view depends on the heading: spin the robot on the spot, in
# the middle of corridor 6 and then close to its north wall, and read the
# class of view of every heading from the cameras.

# %%
headings = np.radians(np.arange(-180, 180, 10))
spots = {"middle of corridor 6": (2.7, 4.5), "corridor 6, 0.25 m from its north wall": (2.7, 4.75)}
spins = {}
world = navmem.World(paper)
for name, (x0, y0) in spots.items():
    spins[name] = [pim.classify_view(pim.cameras.render((x0, y0, h)))[1] for h in headings]
    print(f"{name}: classes of view", spins[name])

# %% [markdown]
# Looking along the corridor (0 and ±180 degrees) and across it (±90)
# give different classes; in between, the class changes every few tens of
# degrees. Close to the wall the pattern is much the same: one class of
# view stands for many poses. The next figure shows the classes over many random poses
# in one region of every kind (`lab.plot_view_classes`), and below, the
# profile each class stands for.

# %%
fig, ax = plt.subplots(figsize=(10, 3.4), layout="constrained")
cmap = plt.get_cmap("tab10", K)
for row, classes in enumerate(spins.values()):
    ax.scatter(np.degrees(headings), np.full(len(headings), row), c=cmap(np.array(classes)), s=150, marker="s")
    for h, k in zip(np.degrees(headings), classes):
        ax.text(h, row, str(k), ha="center", va="center", fontsize=7, color="w")
ax.set_yticks([0, 1], [name.replace(", ", ",\n") for name in spins])
ax.set_ylim(-0.6, 1.6)
ax.set_xticks(range(-180, 181, 45))
ax.set_xlabel("heading [degrees from east]: the corridor runs east-west (0, ±180), its north wall is at +90")
ax.set_title("the class of view, heading by heading, as the robot turns on the spot",
             fontsize=10)
save(fig, "t05_spin.png")

lab.plot_view_classes(pim, n=budget(small=120, full=300, test=40), path=OUT / "t05_view_classes.png")
print("wrote", OUT / "t05_view_classes.png")

# %% [markdown]
# ## What to take away
# - The class of view is unsupervised: K = 8 clusters of distance profiles,
#   found by running means (`vq_update`).
# - It depends on heading and distance from the walls, and a region's kind
#   shapes which classes occur; it does not say which region it is (that
#   is the class of region).
# - Different situations can share a class of view: that is the aliasing
#   that the turned-angle memory resolves (tutorial 7).
#
# Try `navmem.ViewSettings(n_classes=4)` or `16` in `train_pim(..., view=...)`
# and look at the figures again.

# %% [markdown]
# ## Exercises
#
# 1. Train the View Classifier with `navmem.ViewSettings(n_classes=...)` 5,
#    12 and 27. How does the number of classes change what one class means
#    (`lab.plot_view_classes`)?
# 2. Add noise to the strips before `navmem.distance_profiles` (a few grey
#    levels of Gaussian noise): how much does the profile error against
#    `navmem.true_profiles` grow?
# 3. Turn on the spot at the four-way crossing and count how often the class
#    of view changes in a full turn. Which classes come back at the same
#    headings?
