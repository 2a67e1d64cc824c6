# %% [markdown]
# # Tutorial 9: writing your own behaviour plugin
#
# The paper's fifteen behaviours (and a sixteenth, turn_back, for dead ends)
# are plugins: plain Python modules of a few constants, which the
# coordinator discovers, checks and registers. You
# can add your own the same way, as a file in navmem's `behaviours/` folder
# or, better, in a package of your own that lists it under the entry-point
# group `navmem.behaviours`.
#
# This tutorial writes a new behaviour, "cross a corridor blind", checks
# it, learns it and compares it with the paper's "cross corridor"; then it
# shows how navmem reports plugins that are broken, and how to package
# yours so that `pip install` makes navmem find it.
#
# Everything it writes goes to `tutorials/output/` (or `$NAVMEM_OUT`);
# `NAVMEM_BUDGET=full` learns for 10,000 decisions instead of 2,000.

# %%
import importlib
import importlib.util
import sys
import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import navmem

from tutorial import OUT, budget

ITERATIONS = budget(small=2_000, full=10_000, test=400)

# %% [markdown]
# ## What a plugin looks like
# `navmem.behaviour_registry()` is the one registry of behaviours that the
# coordinator, the learners and the lab fall back to: discovered on first
# use, then the same object every time. Here is the paper's "cross
# corridor" from it, as navmem ships it:

# %%
registry = navmem.behaviour_registry()
cross = registry["cross_corridor"]
print("origin:", cross.origin)
source = Path(cross.origin.split(" (")[1].rstrip(")"))
print(source.read_text())

# %% [markdown]
# The constants a plugin declares (navmem.py, section 7):
#
# | constant | what it says | values |
# |---|---|---|
# | `NAME` | a unique lower-case name | `"cross_corridor"` |
# | `REGION_KINDS` | where it applies | a tuple of `corridor`, `curve`, `three_way`, `four_way` |
# | `INPUTS` | what it senses | `navmem.SIGHT` (view + contact), `navmem.BLIND` (contact + turned angle), or all three |
# | `ENTRY` | for a three-way crossing: its wall on the way in | `any`, `wall_ahead`, `wall_left`, `wall_right` |
# | `EXIT` | where it leaves, relative to the way in | `straight`, `left`, `right`, `away` (from a wall) |
# | `ENDS` | when its activation ends | `region_left`, or `contact_released` for a go-away |
# | `REWARDS` | optional overrides of `navmem.DEFAULT_REWARDS` | e.g. `{"contact": -2.0}` |
# | `TIMEOUT` | optional: decisions before it gives up | e.g. `100` |
#
# and a docstring whose first line says what it does.
#
# ## A new behaviour: cross a corridor blind
# Could the robot cross a corridor without looking, as it turns in curves,
# feeling the walls and remembering how far it has turned? We make it pay
# twice as much for touching a wall, since it has nothing else to steer by.
# The module goes into a package folder of its own, `my_behaviours`.

# %%
site = OUT / "t09_site"                          # a folder we will put on sys.path, like site-packages
package = site / "my_behaviours"
package.mkdir(parents=True, exist_ok=True)
(package / "__init__.py").write_text('"""My navmem behaviours."""\n')
(package / "cross_corridor_blind.py").write_text(textwrap.dedent('''\
    """Cross a corridor blind: feel the walls and remember the turned angle, never look."""

    NAME = "cross_corridor_blind"
    REGION_KINDS = ("corridor",)
    INPUTS = ("class_of_contact", "class_of_turned_angle")     # navmem.BLIND
    ENTRY = "any"
    EXIT = "straight"
    ENDS = "region_left"
    REWARDS = {"contact": -2.0}                                # walls are all it has to steer by
    '''))
print("wrote", package / "cross_corridor_blind.py")

# %% [markdown]
# ## Check it, register it
# `check_behaviour` reads the module against the contract and returns the
# `Behaviour` the coordinator will use (or raises an error naming every
# problem). A registry takes it beside the sixteen: here a fresh one of our
# own (`BehaviourRegistry.discover()` discovers anew and caches nothing), so
# that the one registry stays as it was.

# %%
spec = importlib.util.spec_from_file_location("cross_corridor_blind", package / "cross_corridor_blind.py")
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
blind = navmem.check_behaviour(module)
print(blind)
print("doc:", blind.doc, "| contact reward:", blind.rewards["contact"], "| timeout:", blind.timeout)
mine = navmem.BehaviourRegistry.discover()
mine.register(module)
print(mine, "->", [b.name for b in mine.for_region("corridor")])

# %% [markdown]
# ## Learn it and compare
# Any `Behaviour` can learn with `train_behaviour`, registered or not.

# %%
results = {}
for b in (cross, blind):
    learner = navmem.train_behaviour("paper", b, ITERATIONS, seed=0)
    tests = learner.test(30, seed=1)
    results[b.name] = (learner, tests)
    ok = sum(a.outcome == "right_region" for a in tests)
    ends = {o: sum(a.outcome == o for a in tests) for o in sorted({a.outcome for a in tests})}
    print(f"{b.name:22s} {'at sight' if b.at_sight else 'blind':8s}: {len(learner.history):4d} activations learning; "
          f"testing {ok}/{len(tests)} right, {np.mean([a.contacts for a in tests]):.1f} contacts, "
          f"{np.mean([a.steps for a in tests]):.1f} decisions; ends {ends}")

fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), layout="constrained")
for (name, (learner, tests)), colour in zip(results.items(), ("tab:blue", "tab:purple")):
    right = np.array([a.outcome == "right_region" for a in learner.history], float)
    k = 15
    axes[0].plot(np.arange(k, len(right) + 1), 100 * np.convolve(right, np.ones(k) / k, "valid"), color=colour,
                 label=name)
    outcomes = ("right_region", "wrong_region", "timeout")
    counts = [sum(a.outcome == o for a in tests) for o in outcomes]
    axes[1].bar(np.arange(3) + (-0.2 if name == cross.name else 0.2), counts, width=0.4, color=colour, label=name)
axes[0].set_xlabel("activation while learning")
axes[0].set_ylabel(f"right region, mean of {k} [%]")
axes[0].set_title(f"learning ({ITERATIONS} decisions each)", fontsize=10)
axes[0].set_ylim(0, 105)
axes[0].legend(fontsize=8)
axes[1].set_xticks(range(3), ["right region", "wrong region", "time-out"])
axes[1].set_ylabel("test activations")
axes[1].set_title("testing: how 30 activations each ended (exploration off)", fontsize=10)
axes[1].legend(fontsize=8)
fig.suptitle("your own behaviour against the paper's: crossing a corridor blind or at sight", fontsize=10)
fig.savefig(OUT / "t09_compare.png", dpi=110)
plt.close(fig)
print("wrote", OUT / "t09_compare.png")

# %% [markdown]
# Compare learning (left) with testing (right). While learning, exploration
# keeps shaking a stuck robot loose; in testing it follows its table alone,
# and a blind robot in a corridor has little to tell one place from
# another: its contacts and how far it has turned. Is that enough? Try
# more decisions of learning, or `navmem.SIGHT_AND_MEMORY` as its inputs.
#
# ## Broken plugins are reported by name
# Two more modules: one breaks the contract, one cannot even be imported.
# `check_behaviour` names the module and every problem:

# %%
(package / "sideways.py").write_text(textwrap.dedent('''\
    """Leave a corridor sideways (there is no such exit)."""
    NAME = "Sideways"
    REGION_KINDS = ("corridor",)
    INPUTS = ("class_of_view", "class_of_smell")
    EXIT = "sideways"
    ENDS = "region_left"
    '''))
(package / "explodes.py").write_text('"""A plugin with a bug at import time."""\nraise RuntimeError("boom")\n')
spec = importlib.util.spec_from_file_location("my_behaviours.sideways", package / "sideways.py")
bad = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bad)
try:
    navmem.check_behaviour(bad)
except navmem.BehaviourError as err:
    print("BehaviourError:", err)

# %% [markdown]
# ## Installed plugins: the entry-point group `navmem.behaviours`
# An installed package tells navmem about its behaviours in its metadata:
# an entry point per behaviour module in the group `navmem.behaviours`.
# Discovery scans navmem's own `behaviours/` package first, then every
# installed package's entry points. What `pip install` would write into
# site-packages is a `*.dist-info` folder; we write one by hand into our
# folder and put it on `sys.path`, which is all `pip` does that matters
# here.
#
# The one registry was discovered before our package existed, and it keeps
# what it found. `navmem.behaviour_registry(refresh=True)` forgets what
# Python cached of the plugin folders and discovers again: that is the call
# to make after writing or installing a plugin while a REPL or notebook
# runs.

# %%
info = site / "my_behaviours-0.1.dist-info"
info.mkdir(exist_ok=True)
(info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-behaviours\nVersion: 0.1\n")
(info / "entry_points.txt").write_text(textwrap.dedent('''\
    [navmem.behaviours]
    cross_corridor_blind = my_behaviours.cross_corridor_blind
    sideways = my_behaviours.sideways
    explodes = my_behaviours.explodes
    '''))
sys.path.insert(0, str(site))
print("before refresh:", navmem.behaviour_registry())       # still the sixteen it found first
found = navmem.behaviour_registry(refresh=True)
assert navmem.behaviour_registry() is found                 # from now on, the one registry
print("after refresh: ", found)
print("found:", found["cross_corridor_blind"].origin)
for module_name, problem in found.problems:
    print("problem:", module_name, "->", problem)
assert len(found) == 17 and len(found.problems) == 2

# %% [markdown]
# The broken plugins do not stop the others. Two plugins with one name,
# though, are an error naming both, since the coordinator could not tell
# which one is meant:

# %%
clash = OUT / "t09_clash"
(clash / "copycat").mkdir(parents=True, exist_ok=True)
(clash / "copycat" / "__init__.py").write_text("")
(clash / "copycat" / "cross.py").write_text(source.read_text())       # a copy of cross corridor
(clash / "copycat-0.1.dist-info").mkdir(exist_ok=True)
(clash / "copycat-0.1.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: copycat\nVersion: 0.1\n")
(clash / "copycat-0.1.dist-info" / "entry_points.txt").write_text("[navmem.behaviours]\ncross = copycat.cross\n")
sys.path.insert(0, str(clash))
importlib.invalidate_caches()
try:
    navmem.BehaviourRegistry.discover()
except navmem.BehaviourError as err:
    print("BehaviourError:", err)
sys.path.remove(str(clash))
importlib.invalidate_caches()

# %% [markdown]
# The one registry now holds our plugin, so a coordinator made from now on
# would want a learner for it too. Take our folder off `sys.path` and
# refresh once more: the sixteen again (the paper's fifteen and turn_back).

# %%
sys.path[:] = [p for p in sys.path if p != str(site)]     # (a runner may have taken it off already)
print(navmem.behaviour_registry(refresh=True))
assert len(navmem.behaviour_registry()) == 16

# %% [markdown]
# ## Making it a real package
# For `pip install`, put the module in a package with a `pyproject.toml`
# that declares the entry point (the broken ones left out):
#
# ```
# my-navmem-behaviours/
#     pyproject.toml
#     my_behaviours/
#         __init__.py
#         cross_corridor_blind.py
# ```
#
# ```toml
# [build-system]
# requires = ["setuptools>=61"]
# build-backend = "setuptools.build_meta"
#
# [project]
# name = "my-navmem-behaviours"
# version = "0.1"
# dependencies = ["navmem"]
#
# [project.entry-points."navmem.behaviours"]
# cross_corridor_blind = "my_behaviours.cross_corridor_blind"
# ```
#
# Then `pip install ./my-navmem-behaviours`, and `navmem behaviours` lists
# sixteen, yours with where it came from. The next cell writes that folder
# for you (it does not install it).

# %%
project = OUT / "my-navmem-behaviours"
(project / "my_behaviours").mkdir(parents=True, exist_ok=True)
(project / "my_behaviours" / "__init__.py").write_text('"""My navmem behaviours."""\n')
(project / "my_behaviours" / "cross_corridor_blind.py").write_text((package / "cross_corridor_blind.py").read_text())
(project / "pyproject.toml").write_text(textwrap.dedent('''\
    [build-system]
    requires = ["setuptools>=61"]
    build-backend = "setuptools.build_meta"

    [project]
    name = "my-navmem-behaviours"
    version = "0.1"
    dependencies = ["navmem"]

    [project.entry-points."navmem.behaviours"]
    cross_corridor_blind = "my_behaviours.cross_corridor_blind"
    '''))
print("wrote", project, "- install it with: python -m pip install", project)

# %% [markdown]
# ## What to take away
# - A behaviour is data, not code: what it senses, where it applies, how it
#   ends and is rewarded. navmem's learner and coordinator do the rest.
# - `check_behaviour` tells you what is wrong with one, by name; discovery
#   keeps going past broken plugins and reports them.
# - The coordinator needs a learner for every behaviour it discovers, so an
#   installed plugin joins every navigation task; while you experiment,
#   keep yours uninstalled and learn it with `train_behaviour`.

# %% [markdown]
# ## Exercises
#
# 1. Write a behaviour `cross_corridor_slow` that may only use the actions
#    forward and back (`ACTIONS = ("forward", "back")`). Does it still learn,
#    and what does it do at a contact?
# 2. Break the plugin on purpose three ways (a NAME with a capital, an
#    unknown input, a missing EXIT) and read what `navmem.check_behaviour`
#    says for each.
# 3. Give your blind corridor behaviour the turned angle (`navmem.BLIND`) and
#    compare it with the sighted one after the same decisions: what does it
#    lose without the class of view?
