# %% [markdown]
# # Tutorial 1: the map, the robot and its sensors
#
# navmem's robot lives in a maze of *regions*: corridors, curves, three-way
# and four-way crossings, each one square tile, "identical except for a
# translation or a rotation". This tutorial loads the paper's environment,
# puts the robot in it, drives it into a wall and looks at what its cameras
# and contact sensors report.
#
# Every tutorial imports two layers. `navmem` is the paper's system and
# nothing else (the file navmem.py: map, world and robot, cameras, image
# module, learning, memory, behaviours, coordinator). `navmem_lab`, imported
# as `lab`, is what is built on top of it: plots, experiments, sweeps, the
# demo. So `navmem.World` is the paper's robot and `lab.plot_view` a
# picture of it: the prefix says which layer a name comes from.
#
# Run it as a script (`python tutorials/t01_world.py`) or open it as a
# notebook; its figures go to `tutorials/output/` (or to `$NAVMEM_OUT`).

# %%
import math

import navmem
import navmem_lab as lab

from tutorial import OUT

# %% [markdown]
# ## The map
# A map is a text file, one character per region tile. The paper's map has
# 18 regions, labelled as in the paper's Figure 3.

# %%
paper = navmem.load_map("paper")
print(paper)
print(paper.text())
for kind in navmem.REGION_KINDS:
    print(f"{kind:10s}", sorted((r.label for r in paper.regions if r.kind == kind), key=int))

# %% [markdown]
# A map is easy to write yourself: `F 7 L J` are the corners, `- |` the
# corridors, `E 3 T ^` the three-way crossings and `+` the four-way one.

# %%
mine = navmem.parse_map("""
F-T-7
|.|.|
L-^-J
""", name="mine")
print(mine, mine.region_graph(), sep="\n")

# %% [markdown]
# ## The robot
# A disk with two wheels. Each action is a pair of wheel speeds; a step
# reports how far the robot moved, how much it turned (the memory of later
# tutorials adds this up) and what its four contact sensors feel.

# %%
x, y = paper.region(6).centre            # corridor 6, running east-west
world = navmem.World(paper, pose=(x, y, math.pi / 2))   # facing its north wall
print(world)
print("actions:", navmem.ACTION_NAMES)
for k in range(25):
    step = world.step("forward")
    if step.blocked:
        print(f"blocked after {k + 1} steps: contacts (front, back, left, right)={step.contacts}")
        break
print("class of contact:", step.class_of_contact, navmem.CONTACT_CLASSES[step.class_of_contact])
turn = world.step("spin_left")
print(f"a spin turns {math.degrees(turn.rotation):.1f} degrees, even against a wall")
assert step.class_of_contact == 6     # the front sensor

# %% [markdown]
# ## What the cameras see
# Two cameras 10 cm apart, 100x100 pixels each, reduced to 10x10 as in the
# paper. Every column also carries its true depth: later tutorials check a
# stereo matcher against it. `lab.plot_view` draws the map from above with
# the robot, both camera images, their reductions and the depths.

# %%
world.reset((4.5, 4.5, math.pi / 2))     # the four-way crossing, looking north
view = world.see()
print(view.left.shape, view.right.shape, "nearest wall", round(float(view.depth_left.min()), 2), "m")
small = world.cameras.reduce(view.left)
red, green, blue = navmem.split_rgb(small)
print("10x10 red plane:\n", red)
lab.plot_view(world, OUT / "t01_view.png")
print("wrote", OUT / "t01_view.png")

# %% [markdown]
# ## Exercises
#
# 1. Drive the robot from the centre of the four-way crossing 5
#    (`world.reset((4.5, 4.5, math.pi / 2))`) with `"forward"` until
#    `step.blocked`. How many steps did it take, and which class of contact
#    (`step.class_of_contact`, `navmem.CONTACT_CLASSES`) did it end with?
#    Turn it with `"spin_left"` until the contact is released: how many steps
#    is a quarter turn?
# 2. Print `paper.text()` and write a map of your own: a T-maze of five tiles
#    as a string, read with `navmem.parse_map(text, name="mine")` (the tiles
#    are in `navmem.TILES`). Give it one bad character and read the
#    `MapError`: which line and column does it name?
# 3. `lab.plot_view` at three poses of corridor 6: its middle, 0.3 m off it,
#    and facing a wall. Which of the cameras' depths (`view.depth_left`)
#    tells the three apart?
