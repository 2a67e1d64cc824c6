# %% [markdown]
# # Tutorial 3: LVQ2 by hand
#
# The Region Classifier is built of LVQ2 networks (Kohonen's Learning Vector
# Quantization). A network is a *codebook*: a few prototype vectors, each
# with a class. An input gets the class of its nearest prototype. Learning
# moves the prototypes. The paper's rule, LVQ2, moves two at a time:
#
# > the reference vector is modified when a given training vector satisfies
# > the following three conditions: the nearest class to the given vector
# > must be incorrect, the next-nearest class to the given vector must be
# > correct and, the training vector must fall inside a small, symmetric
# > window defined around a midpoint of the incorrect reference vector and
# > the correct reference vector.
#
# This tutorial runs that rule step by step: first on a toy problem in two
# dimensions, where we can watch the prototypes move, then on the robot's
# views. Every step calls navmem's own one-sample rules (`in_window`,
# `lvq1_update`, `lvq2_update`).
#
# Figures go to `tutorials/output/` (or `$NAVMEM_OUT`). `NAVMEM_BUDGET=full`
# uses more views and epochs (a few seconds more).

# %%
import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import budget, save

# %% [markdown]
# ## A toy problem: three classes in the plane
# Three overlapping Gaussian clouds. Two prototypes per class start on
# training samples that a vote of their 5 nearest neighbours classifies
# correctly (`init_class_balanced`), as navmem's networks do.

# %%
rng = np.random.default_rng(0)
centres = np.array([[0.0, 0.0], [2.2, 0.0], [1.1, 1.9]])
n_per_class = 120
y = np.repeat(np.arange(3), n_per_class)
X = centres[y] + rng.normal(0.0, 0.75, (len(y), 2))
colours = np.array(["tab:blue", "tab:orange", "tab:green"])


def accuracy(m, labels, X, y):
    """Share of samples whose nearest prototype has their class."""
    nearest = np.argmin(((X[:, None, :] - m[None]) ** 2).sum(axis=2), axis=1)
    return float(np.mean(labels[nearest] == y))


m0, labels = navmem.init_class_balanced(X, y, 2, rng)
print("prototype classes:", labels)
print(f"accuracy of the initial codebook: {accuracy(m0, labels, X, y):.3f}")

# %% [markdown]
# ## One step, by hand
# Take a sample that the codebook gets wrong. Its nearest prototype i has
# the wrong class; if the next-nearest prototype j has the right one, LVQ2
# looks at the *window*: x must lie near the midplane of i and j,
#
#     min(d_i/d_j, d_j/d_i) > s,   s = (1 - w)/(1 + w),
#
# with w the relative width of the window (0.2 to 0.3; navmem's default
# 0.3 gives s = 0.538). Then i is pushed away from x and j pulled towards it:
#
#     m_i <- m_i - α(x - m_i),   m_j <- m_j + α(x - m_j).

# %%
w, alpha = 0.3, 0.2


def two_nearest(m, x):
    d = np.linalg.norm(m - x, axis=1)
    i, j = np.argsort(d, kind="stable")[:2]
    return int(i), int(j), d


candidates = []                          # misclassified, runner-up right, in the window
for n in range(len(X)):
    i, j, d = two_nearest(m0, X[n])
    if labels[i] != y[n] and labels[j] == y[n] and navmem.in_window(d[i], d[j], w):
        candidates.append((d[i] + d[j], n))
n = min(candidates)[1]                   # the one nearest to its two prototypes, to see it best
i, j, d = two_nearest(m0, X[n])
x, cls = X[n], y[n]
print(f"sample {n}: class {cls}; nearest prototype {i} (class {labels[i]}, d = {d[i]:.3f}), "
      f"next-nearest {j} (class {labels[j]}, d = {d[j]:.3f})")
print(f"ratio min(d_i/d_j, d_j/d_i) = {min(d[i] / d[j], d[j] / d[i]):.3f} > s = {(1 - w) / (1 + w):.3f}: "
      f"in the window = {navmem.in_window(d[i], d[j], w)}")
m1 = navmem.lvq2_update(m0, labels, x, cls, alpha, w)
moved = np.flatnonzero(np.any(m1 != m0, axis=1))
print("prototypes moved:", moved.tolist())
print(f"m_i: {m0[i].round(3)} -> {m1[i].round(3)} (pushed away from x)")
print(f"m_j: {m0[j].round(3)} -> {m1[j].round(3)} (pulled towards x)")
by_hand_j = m0[j] + alpha * (x - m0[j])
assert np.allclose(m1[j], by_hand_j) and len(moved) == 2

# %% [markdown]
# LVQ2 does nothing at all in every other case: a right nearest prototype,
# two wrong nearest prototypes, or a sample outside the window (too deep
# inside one prototype's cell). Count how often each case happens over the
# whole training set:

# %%
cases = {"nearest right": 0, "both wrong": 0, "outside the window": 0, "LVQ2 moves": 0}
for xn, yn in zip(X, y):
    a, b, dn = two_nearest(m0, xn)
    if labels[a] == yn:
        cases["nearest right"] += 1
    elif labels[b] != yn:
        cases["both wrong"] += 1
    elif not navmem.in_window(dn[a], dn[b], w):
        cases["outside the window"] += 1
    else:
        cases["LVQ2 moves"] += 1
print(cases)

# %% [markdown]
# ## Training: place with LVQ1, refine with LVQ2
# Kohonen's advice, which navmem follows: LVQ2 only refines the borders
# between classes, and run for long it drifts, so the prototypes are first
# placed by LVQ1 (move the nearest prototype towards a sample of its class,
# away from one of another), then LVQ2 runs briefly. Both at a learning rate
# falling linearly to zero (`linear_rate`). Here the prototypes start badly
# placed, all near the middle, so that we can watch them travel.

# %%
def train(m, rule, epochs, alpha0, rng, path):
    """Visit the samples ``epochs`` times in random order with one rule; record every position."""
    T, t = epochs * len(X), 0
    for _ in range(epochs):
        for n in rng.permutation(len(X)):
            a = navmem.linear_rate(alpha0, t, T)
            if rule == "lvq1":
                m = navmem.lvq1_update(m, labels, X[n], y[n], a)
            else:
                m = navmem.lvq2_update(m, labels, X[n], y[n], a, w)
            path.append(m)
            t += 1
    return m


start = X.mean(axis=0) + rng.normal(0, 0.15, m0.shape)
epochs = budget(small=(8, 4), full=(20, 10), test=(3, 2))
path = [start]
placed = train(start, "lvq1", epochs[0], 0.05, rng, path)
n_lvq1 = len(path)
refined = train(placed, "lvq2", epochs[1], 0.03, rng, path)
path = np.array(path)
for name, m in (("start", start), ("after LVQ1", placed), ("after LVQ2", refined)):
    print(f"{name:11s} accuracy {accuracy(m, labels, X, y):.3f}")

# %% [markdown]
# The figure: left, the one step above with its window (shaded: every point
# whose two nearest prototypes are m_i and m_j and that falls in their
# window: a band around the midplane between them);
# right, the prototypes' paths during training and the classes they give
# to every point of the plane at the end.

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 5.6), layout="constrained")
gx, gy = np.meshgrid(np.linspace(-2.5, 4.7, 300), np.linspace(-2.5, 4.4, 300))
grid = np.stack([gx.ravel(), gy.ravel()], axis=1)
ax = axes[0]
dg = np.linalg.norm(grid[:, None, :] - m0[None], axis=2)
pair = np.sort(np.argsort(dg, axis=1)[:, :2], axis=1)                 # each point's two nearest prototypes
theirs = (pair == sorted((i, j))).all(axis=1)
window = np.array([t and navmem.in_window(a, b, w)
                   for t, a, b in zip(theirs, dg[:, i], dg[:, j])]).reshape(gx.shape)
ax.contourf(gx, gy, window, levels=[0.5, 1.5], colors=["0.85"])
ax.scatter(*X.T, c=colours[y], s=7, alpha=0.45)
for k, p in enumerate(m0):
    ax.scatter(*p, marker="D", s=80, c=colours[labels[k]], edgecolors="k", zorder=3)
ax.scatter(*x, marker="*", s=260, c=colours[cls], edgecolors="k", zorder=4, label=f"the sample x (class {cls})")
for k, verb in ((i, "pushed away"), (j, "pulled in")):
    ax.annotate("", xy=m1[k], xytext=m0[k], arrowprops=dict(arrowstyle="-|>", lw=1.5, color="k", shrinkA=0, shrinkB=0))
    ax.scatter(*m1[k], marker="D", s=80, facecolors="none", edgecolors="k", zorder=3)
    ax.annotate(f"m_{'i' if k == i else 'j'} {verb}", m0[k], textcoords="offset points", xytext=(-20, -22), fontsize=9)
ax.plot([], [], "s", color="0.85", ms=10, label=f"window of m_i and m_j (w = {w})")
ax.scatter([], [], marker="D", facecolors="none", edgecolors="k", label="after the step")
ax.legend(fontsize=8, loc="upper left")
ax.set_title(f"one LVQ2 step (α = {alpha}): the nearest prototype is wrong,\n"
             "the next-nearest right, and x is in their window", fontsize=10)
ax = axes[1]
nearest = np.argmin(((grid[:, None, :] - refined[None]) ** 2).sum(axis=2), axis=1)
ax.contourf(gx, gy, labels[nearest].reshape(gx.shape), levels=[-0.5, 0.5, 1.5, 2.5], colors=colours, alpha=0.15)
ax.scatter(*X.T, c=colours[y], s=7, alpha=0.35)
for k in range(len(labels)):
    ax.plot(path[:n_lvq1, k, 0], path[:n_lvq1, k, 1], color=colours[labels[k]], lw=1.2)
    ax.plot(path[n_lvq1 - 1:, k, 0], path[n_lvq1 - 1:, k, 1], color="k", lw=1.6)
    ax.scatter(*refined[k], marker="D", s=80, c=colours[labels[k]], edgecolors="k", zorder=3)
    ax.scatter(*start[k], marker="o", s=25, c="w", edgecolors=colours[labels[k]], zorder=3)
ax.plot([], [], color="0.4", label="LVQ1 placement (class colour)")
ax.plot([], [], color="k", lw=1.6, label="LVQ2 refinement")
ax.legend(fontsize=8, loc="upper left")
ax.set_title(f"training: accuracy {accuracy(start, labels, X, y):.2f} at the start (circles), "
             f"{accuracy(placed, labels, X, y):.2f} after LVQ1,\n{accuracy(refined, labels, X, y):.2f} after LVQ2 "
             "(diamonds); shading: the class each point gets", fontsize=10)
for ax in axes:
    ax.set_xlim(-2.5, 4.7)
    ax.set_ylim(-2.5, 4.4)
    ax.set_aspect("equal")
    ax.set_xlabel("feature 1")
    ax.set_ylabel("feature 2")
save(fig, "t03_toy.png")

# %% [markdown]
# ## The same rules on the robot's views
# Now the inputs are what one first-layer network of the Region Classifier
# reads: the blue plane of the left camera's 10x10 image, 100 numbers. We
# take views of four corridors (6, 12, 4 and 2: regions "identical except
# for a translation or a rotation", told apart only by their walls'
# colours), with sensor noise, as `make_view_data` samples them for the
# real classifier; and a second, independent set to test on.
#
# Inputs are z-scored first (`fit_scaling`): distances decide everything in
# LVQ, and z-scoring keeps any one pixel from outvoting the others.

# %%
paper = navmem.load_map("paper")
cams = navmem.StereoCameras(paper)
regions = ["6", "12", "4", "2"]
per_region = budget(small=30, full=100, test=12)
train = lab.make_view_data(cams, per_region, np.random.default_rng(1), regions=regions)
test = lab.make_view_data(cams, per_region, np.random.default_rng(2), regions=regions)
print(train, test)
classes = {int(r): k for k, r in enumerate(np.unique(train.region))}      # region index -> class 0..3
ytr = np.array([classes[int(r)] for r in train.region])
yte = np.array([classes[int(r)] for r in test.region])
PLANE = 2                                                   # navmem.PLANE_NAMES[2] == "left blue"
Xtr, Xte = navmem.image_planes(train.images)[PLANE], navmem.image_planes(test.images)[PLANE]
mean, scale = navmem.fit_scaling(Xtr)
Ztr, Zte = (Xtr - mean) / scale, (Xte - mean) / scale
print("inputs per view:", Ztr.shape[1])

# %% [markdown]
# Three prototypes per region, then LVQ1 and LVQ2 by hand, one sample at a
# time, exactly as on the toy problem, with navmem's default epochs and
# rates (10 passes of LVQ1 from α = 0.02, one of LVQ2 from α = 0.03).

# %%
vrng = np.random.default_rng(3)
mv0, lv = navmem.init_class_balanced(Ztr, ytr, 3, vrng)
mv, T, t = mv0.copy(), 0, 0
view_epochs = (10, 1)
for rule, n_epochs, alpha0 in (("lvq1", view_epochs[0], 0.02), ("lvq2", view_epochs[1], 0.03)):
    T, t = n_epochs * len(Ztr), 0
    for _ in range(n_epochs):
        for n in vrng.permutation(len(Ztr)):
            a = navmem.linear_rate(alpha0, t, T)
            mv = (navmem.lvq1_update(mv, lv, Ztr[n], ytr[n], a) if rule == "lvq1"
                  else navmem.lvq2_update(mv, lv, Ztr[n], ytr[n], a))
            t += 1
    print(f"after {rule}: test accuracy {accuracy(mv, lv, Zte, yte):.3f}")
before, after = accuracy(mv0, lv, Zte, yte), accuracy(mv, lv, Zte, yte)
print(f"test accuracy: initial codebook {before:.3f}, trained {after:.3f} (chance 0.25)")
nearest_view = np.argmin(((Zte[:, None, :] - Ztr[None]) ** 2).sum(axis=2), axis=1)
print(f"for comparison, 1-nearest-neighbour over all {len(Ztr)} training views: "
      f"{np.mean(ytr[nearest_view] == yte):.3f}")

# %% [markdown]
# navmem's `LVQNetwork.fit` does the same (class-balanced start, LVQ1
# placement, a short LVQ2 run) for many networks at once, vectorised; the
# tests check it step for step against the one-sample rules used above.

# %%
net = navmem.LVQNetwork.fit(Xtr, ytr, 3, np.random.default_rng(3))
fitted = float(np.mean(net.predict(Xte) == yte))
print(net)
print(f"LVQNetwork.fit on the same plane: test accuracy {fitted:.3f}")

# %%
fig, axes = plt.subplots(4, 7, figsize=(9, 5.6), layout="constrained", width_ratios=[1, 1, 1, 0.3, 1, 1, 1])
for r, label in enumerate(regions):
    c = classes[paper.region(label).index]
    for block, book in enumerate((mv0, mv)):
        for k, proto in enumerate(book[lv == c]):
            ax = axes[r, 4 * block + k]
            ax.imshow(np.clip(proto * scale + mean, 0, 255).reshape(10, 10), cmap="gray", vmin=0, vmax=255,
                      interpolation="nearest")
    axes[r, 0].set_ylabel(f"corridor {label}\n({paper.region(label).palette})", fontsize=9)
    axes[r, 3].axis("off")
for ax in axes.flat:
    ax.set_xticks([])
    ax.set_yticks([])
axes[0, 1].set_title(f"initial prototypes: {before:.0%} of test views right", fontsize=9)
axes[0, 5].set_title(f"after LVQ1 + LVQ2: {after:.0%} right", fontsize=9)
fig.suptitle(f"one first-layer network ({navmem.PLANE_NAMES[PLANE]} plane, 10x10): three prototypes a corridor",
             fontsize=10)
save(fig, "t03_views.png")

# %% [markdown]
# ## What to take away
# - LVQ2 moves two prototypes, and only for a sample near the border of two
#   classes, misclassified, whose runner-up is right.
# - The window keeps it from moving on samples deep inside a wrong cell,
#   where a border move would do more harm than good.
# - One colour plane of one camera tells four corridors apart better than
#   chance, but far from perfectly: the Region Classifier combines six
#   such networks, and two more layers (tutorial 4).
#
# Try: w = 0.1 or 0.5 in the window figure; LVQ2 alone from the bad start
# (skip the LVQ1 placement) and see how little it moves.

# %% [markdown]
# ## Exercises
#
# 1. Run the training with `window` 0.1, 0.3 and 0.6 (the last argument of
#    `navmem.lvq2_update`). How many updates does each window allow (count
#    `navmem.in_window`), and which gives the best accuracy on the toy
#    problem?
# 2. Start LVQ2 from random prototypes instead of placing them with LVQ1
#    first. What happens to the accuracy, and why does the paper's rule need
#    a good start?
# 3. Write `lvq2_update` yourself from its docstring's formula, without
#    looking at navmem's, and check it gives the same prototypes as navmem's
#    on the toy problem (tutorial 10 and the LVQ2 sheet of the guide grade
#    exactly that).
