"""Pictures, and what the REPL and a notebook show: every public class has its own repr, reprs say
what you hold, notebook images; importing navmem imports neither matplotlib nor PIL (a picture
imports them when it is drawn)."""
import inspect
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from helpers import png_size

import navmem
import navmem_lab
from navmem import LearningSettings, Update

ROOT = Path(navmem.__file__).resolve().parent
REGISTRY = navmem.BehaviourRegistry.discover()


def test_every_public_class_has_its_own_repr():
    for name in navmem.__all__:
        obj = getattr(navmem, name)
        if inspect.isclass(obj):
            assert obj.__repr__ is not object.__repr__, name


def test_reprs_say_what_you_hold(learner):
    world = navmem.World("loop", seed=0)
    hits = navmem.cast_rays(world.map.grid, 0.2, 1.3, 0.9, np.ones(3), np.zeros(3))
    assert repr(hits).startswith("RayHits(3 rays, distance ")
    assert repr(learner).startswith("BehaviourLearner('curve_turn_right', ") and "table (1, 6, 8, 6)" in repr(learner)
    assert repr(REGISTRY) == "BehaviourRegistry(16 behaviours)"
    assert repr(navmem.TurnedAngle(8)) == "TurnedAngle(0.0 deg, class 0 of 8 arcs)"
    assert "alpha=0.45" in repr(LearningSettings()) and "arcs=8" in repr(navmem.BehaviourSettings())
    assert repr(Update("real", (0, 0, 1), 2, 0.0, 0.5)) == \
        "Update(kind='real', state=(0, 0, 1), action=2, old=0.0, new=0.5)"


def test_notebook_images(learner, pim_file):
    world = navmem.World("loop", pose=(0.9, 2.7, math.pi / 2))
    for obj in (world.map, world, world.see(), learner, navmem_lab.load_pim(pim_file)):
        width, height = png_size(obj._repr_png_())
        assert width >= 100 and height >= 100, type(obj).__name__


def test_import_navmem_does_not_import_matplotlib():
    code = "import sys, navmem; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=str(navmem.Path(navmem.__file__).parent))
    assert out.stdout.strip() == "False", out.stderr


def test_import_is_light():
    code = "import sys, navmem; print(sorted(m for m in ('matplotlib', 'PIL') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.stdout.strip() == "[]", out.stderr


def test_every_behaviour_has_one_colour_far_from_every_other():
    from navmem_lab.plots import BEHAVIOUR_COLOURS, behaviour_colour
    names = [b.name for b in REGISTRY]
    assert len(names) == 16 and set(BEHAVIOUR_COLOURS) == set(names)
    colours = np.array([behaviour_colour(n) for n in names], float)
    gaps = np.linalg.norm(colours[:, None] - colours[None], axis=2) + np.eye(len(names)) * 1e9
    assert gaps.min() >= 60, "two behaviours' colours are too alike to tell apart"
    assert behaviour_colour("my_plugin") == behaviour_colour("my_plugin") != behaviour_colour("my_other")


def test_the_gif_shows_each_behaviours_colour_exactly_as_the_png():
    """The GIF's shared palette holds the behaviours' colours exactly: a frame maps each to itself."""
    from PIL import Image

    from navmem_lab import demos
    from navmem_lab.plots import BEHAVIOUR_COLOURS
    m = navmem.load_map("paper")
    palette = demos._gif_palette(m, navmem.StereoCameras(m), list(BEHAVIOUR_COLOURS.values()))
    strip = np.array([list(BEHAVIOUR_COLOURS.values())], np.uint8)
    shown = np.asarray(Image.fromarray(strip).quantize(palette=palette, dither=Image.Dither.NONE).convert("RGB"))
    assert np.array_equal(shown, strip)


def test_the_frames_text_keeps_its_spaces():
    from PIL import Image, ImageDraw

    from navmem_lab import demos
    font = demos._font(13)
    draw = ImageDraw.Draw(Image.new("RGB", (10, 10)))
    assert draw.textlength("left camera", font=font) > draw.textlength("leftcamera", font=font) + 2
