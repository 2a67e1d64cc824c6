# %% [markdown]
# # Tutorial 2: what the robot sees
#
# The robot has two cameras mounted side by side, "very close to each other
# in order to provide a stereoscopic vision". This tutorial looks at one
# stereo pair the way the paper's system does:
#
# 1. the two 100x100 images and the parallax between them;
# 2. the reduction to 10x10 pixels and the RGB splitting, which feed the
#    Region Classifier (the class of region, tutorial 4);
# 3. the distance profile measured from the stereo pair, which feeds the
#    View Classifier (the class of view, tutorial 5).
#
# Run it as a script (`python tutorials/t02_views.py`) or open it as a
# notebook; its figures go to `tutorials/output/` (or to `$NAVMEM_OUT`).

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

import navmem
import navmem_lab as lab

from tutorial import save

# %% [markdown]
# ## Two cameras, one pose
# The robot stands in corridor 6 of the paper's map, a little off its
# middle, looking east along it. `world.see()` renders both cameras.

# %%
paper = navmem.load_map("paper")
world = navmem.World(paper, pose=(2.3, 4.3, math.radians(10)))
view = world.see()
cams = world.cameras
s = cams.settings
print(cams)
print(f"focal length f = {s.focal_px:.1f} px, baseline B = {s.baseline} m")
print("left", view.left.shape, view.left.dtype, " right", view.right.shape)

# %% [markdown]
# ## Parallax
# The left camera sits 5 cm left of the robot's centre, the right one 5 cm
# right. A wall point at depth Z appears d = f·B/Z pixels further left in
# the right image than in the left one: the *disparity*. Near walls shift
# a lot, far ones hardly at all. The renderer also gives the true depth of
# every column, so we can check.

# %%
depth = view.depth_left
for column in (5, 50, 95):
    z = float(depth[column])
    print(f"column {column:2d}: true depth {z:.2f} m -> disparity f*B/Z = {s.focal_px * s.baseline / z:.1f} px")

# %% [markdown]
# ## The 10x10 reduction and the RGB splitting
# "The original stereo images ... are reduced in a bitmap format of 10x10
# pixels through a bilinear filter", then each is split into its red, green
# and blue planes. Two cameras times three planes: six images of 100
# numbers, the inputs of the six first-layer networks of the Region
# Classifier.

# %%
small_left, small_right = cams.reduce(view.left), cams.reduce(view.right)
planes = navmem.split_rgb(small_left) + navmem.split_rgb(small_right)
print("reduced:", small_left.shape, " planes:", [p.shape for p in planes])
print("left red plane, row 5:", planes[0][5])

fig, axes = plt.subplots(3, 4, figsize=(10, 7.6), layout="constrained")
axes[0, 0].imshow(view.left)
axes[0, 0].set_title("left camera 100x100", fontsize=9)
axes[0, 1].imshow(view.right)
axes[0, 1].set_title("right camera 100x100", fontsize=9)
diff = np.abs(view.left.astype(int) - view.right.astype(int)).sum(axis=2)
axes[0, 2].imshow(diff, cmap="magma")
axes[0, 2].set_title("|left - right|: the parallax\n(bright where near edges shift)", fontsize=9)
axes[0, 3].imshow(lab.top_view(paper, world.pose, scale=4))
axes[0, 3].set_title("where the robot stands (region 6)", fontsize=9)
for row, (cam, small) in enumerate((("left", small_left), ("right", small_right)), start=1):
    axes[row, 0].imshow(small, interpolation="nearest")
    axes[row, 0].set_title(f"{cam} reduced to 10x10", fontsize=9)
    for k, colour in enumerate(("red", "green", "blue")):
        plane = planes[3 * (row - 1) + k]
        axes[row, 1 + k].imshow(plane, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
        axes[row, 1 + k].set_title(f"{cam} {colour} plane (100 inputs)", fontsize=9)
for ax in axes.flat:
    ax.set_xticks([])
    ax.set_yticks([])
fig.suptitle("one stereo view: both images, their parallax, the 10x10 reductions and the six colour planes "
             "(RGB splitting) the Region Classifier reads", fontsize=10)
save(fig, "t02_stereo.png")

# %% [markdown]
# ## The distance profile
# The View Classifier does not read the 10x10 images: it measures how far
# the walls are. Walls are vertical, so every image column sees one wall at
# one depth. The cameras look level, so the horizon is row 50, the middle of
# the 100-row image; navmem matches grey rows 42-58 of the left image, a band
# around it, against the right one (every wall nearer than 0.6 m fills that
# band; the walls are 0.5 m high and the cameras 0.1 m above the floor),
# column by column (block matching), turns each disparity into a depth
# Z = f·B/d, and keeps the median depth in 8 column bands: the *distance
# profile*, 8 numbers in metres.
#
# The grey strips are made here by hand, with the same weights navmem uses.

# %%
rows = navmem.ViewSettings().rows


def grey_strips(view, rows=rows):
    """The (1, 2, rows, 100) grey strips of one stereo view that stereo matching reads."""
    a, b = rows
    weights = np.array([0.299, 0.587, 0.114])
    grey = [np.clip(img[a:b] @ weights + 0.5, 0, 255).astype(np.uint8) for img in (view.left, view.right)]
    return np.stack(grey)[None]


strips = grey_strips(view)
disparity = navmem.column_disparities(strips)[0]
stereo_depth = navmem.depth_from_disparity(disparity, s.focal_px, s.baseline, max_range=10.0)
profile = navmem.distance_profiles(strips, s.focal_px, s.baseline)[0]
truth = navmem.true_profiles(view.depth_left[None])[0]
print("stereo profile [m]:", np.round(profile, 2))
print("true profile   [m]:", np.round(truth, 2))
print(f"median relative error of the profile: {100 * np.median(np.abs(profile - truth) / truth):.1f}%")

# %% [markdown]
# The same for three places, each a different situation: looking down a
# corridor, facing a wall up close, and standing in the four-way crossing.
# Their profiles differ, and that difference is what a class of view
# captures.

# %%
places = {"looking down corridor 6": world.pose,
          "facing a wall in curve 1": (0.9, 0.75, math.radians(-80)),
          "in the four-way crossing 5": (4.5, 4.3, math.radians(60))}
fig, axes = plt.subplots(2, 3, figsize=(12, 6.4), layout="constrained", height_ratios=[1, 1.1])
for k, (name, pose) in enumerate(places.items()):
    v = cams.render(pose)
    st = grey_strips(v)
    d = navmem.depth_from_disparity(navmem.column_disparities(st)[0], s.focal_px, s.baseline, 10.0)
    prof = navmem.distance_profiles(st, s.focal_px, s.baseline)[0]
    true = navmem.true_profiles(v.depth_left[None])[0]
    axes[0, k].imshow(v.left)
    axes[0, k].set_title(f"{name}: left camera", fontsize=9)
    axes[0, k].set_xticks([])
    axes[0, k].set_yticks([])
    ax = axes[1, k]
    ax.plot(v.depth_left, color="k", lw=1.5, label="true depth (renderer)")
    ax.plot(d, ".", color="tab:orange", ms=3, label="stereo depth f·B/d per column")
    edges = np.linspace(0, s.width, len(prof) + 1)
    ax.stairs(prof, edges, baseline=None, color="tab:blue", lw=2, label="distance profile (band medians)")
    ax.set_yscale("log")
    ax.set_ylim(0.2, 12)
    ax.set_xlabel("image column [px]")
    ax.set_ylabel("distance [m]")
    err = np.median(np.abs(prof - true) / true)
    ax.set_title(f"profile error {100 * err:.0f}% (median over 8 bands)", fontsize=9)
    print(f"{name:28s} profile {np.round(prof, 2)}  error {100 * err:.1f}%")
axes[1, 0].legend(fontsize=7, loc="upper left")
fig.suptitle("the distance profile from stereo matching, against the true depth", fontsize=10)
save(fig, "t02_profiles.png")

# %% [markdown]
# Look at the orange dots at the left edge of the wall view: they read 10 m,
# the no-parallax value. A left-image column x can only be matched with the
# right-image column x - d, and near the left edge that column does not
# exist. `distance_profiles` matches those columns the other way round
# (right image against left), so its first band is right where the plain
# per-column disparities are not.
#
# ## What to take away
# - Two 100x100 RGB images a step; their 10x10 reductions split into six
#   colour planes are what the Region Classifier reads. On the paper's map,
#   where every region has the same palette, what they can tell is the
#   walls' shape on entering (which sides are open); on `paper-painted` the
#   colours tell regions apart too.
# - The parallax between the two images gives depth, Z = f·B/d; the median
#   per column band is robust to the odd mismatch.
# - Walls half a metre to a few metres away come out precise; far ones (a
#   disparity of a pixel or two) only roughly, and walls nearer than
#   f·B/30 = 0.17 m (f = 50 px at 90 degrees) need more than the 30 px of
#   disparity the matcher tries. The View Classifier works on the log of the profile, where a far
#   wall's error counts little. Tutorial 5 measures this over many views.

# %% [markdown]
# ## Exercises
#
# 1. Move the robot 0.1 m closer to the wall ahead and draw the parallax
#    again: does the disparity of the wall's columns grow or shrink, and by
#    about how much? Check it against `navmem.depth_from_disparity`.
# 2. The reduction keeps 10x10 of 100x100 pixels. Compare two poses 0.05 m
#    apart in the reduced images (`world.cameras.reduce`): what is the
#    largest pixel difference, and what does it say about how finely a 10x10
#    image can tell poses apart?
# 3. Change `CameraSettings(fov=...)` to a narrower field of view and draw
#    the two cameras again: which parts of a three-way crossing fall out of
#    sight?
