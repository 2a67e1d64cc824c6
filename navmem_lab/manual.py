"""navmem_lab.manual: drive the robot by hand with the keyboard (`navmem play`).

A matplotlib window shows the map from above with the robot and its trajectory beside both
camera images (and their 10x10 reductions), and under them what the robot senses: the class of
contact, the turned angle since it entered the region, the region it is in. Each key press runs
one action for a few physics steps, as MiniGrid's manual control does for its grid worlds:

    arrow up / w      forward            arrow down / s   back
    arrow left / a    spin left          arrow right / d  spin right
    q / e             curve left / right
    backspace / r     a new random pose  escape           close the window

robot_frame() draws that picture (NavMemEnv.render shows the same one). It needs no Gymnasium:
it drives navmem's World itself. ``play(show=False)`` builds the window without showing it, so
that a test (on the Agg backend) can press keys with ManualControl.press.

Uses from navmem.py: check_range (0), World and CONTACT_CLASSES (2. World and robot), StereoView
(3. Stereo cameras), TurnedAngle (6. Memory); from the lab: top_view (plots).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from navmem import (
    CONTACT_CLASSES,
    NavmemError,
    StereoView,
    TurnedAngle,
    World,
    check_range,
)
from navmem_lab.plots import top_view

if TYPE_CHECKING:
    from PIL import Image

PLAY_KEYS = {"up": "forward", "w": "forward", "down": "back", "s": "back", "left": "spin_left", "a": "spin_left",
             "right": "spin_right", "d": "spin_right", "q": "curve_left", "e": "curve_right"}
"""The keys of `navmem play` and the action each one runs (see navmem.ACTIONS)."""


def robot_frame(world: World, view: StereoView, trajectory, text: str) -> Image.Image:
    """The picture of the robot now, as `navmem play` and NavMemEnv.render show it: the top view with the
    trajectory, both cameras and their 10x10 reductions, and a status line ``text``."""
    from PIL import Image, ImageDraw
    top = Image.fromarray(top_view(world.map, world.pose, trajectory, camera=world.cameras.settings,
                                   radius=world.robot.radius))
    size = 2 * world.cameras.settings.width
    width, height = top.width + 2 * size + 30, max(top.height, size + 110)
    frame = Image.new("RGB", (width, height), (250, 250, 250))
    frame.paste(top, (0, 0))
    draw = ImageDraw.Draw(frame)
    for k, (name, img) in enumerate((("left", view.left), ("right", view.right))):
        x = top.width + 10 + k * (size + 10)
        frame.paste(Image.fromarray(img).resize((size, size), Image.NEAREST), (x, 0))
        red = world.cameras.reduce(img)
        frame.paste(Image.fromarray(red).resize((70, 70), Image.NEAREST), (x, size + 8))
        draw.text((x + 78, size + 12), f"{name} camera\n100x100 -> 10x10", fill=(40, 40, 40))
    draw.text((top.width + 10, size + 86), text, fill=(20, 20, 20))
    return frame


def interactive_backend() -> bool:
    """Whether matplotlib's backend can open a window (not Agg, pdf, svg, ... and not the inline one):
    play and NavMemEnv's "human" rendering ask before they show one."""
    import matplotlib
    backend = matplotlib.get_backend().lower()
    try:                                                   # matplotlib >= 3.9
        from matplotlib.backends import BackendFilter, backend_registry
        interactive = backend_registry.list_builtin(BackendFilter.INTERACTIVE)
    except ImportError:
        from matplotlib import rcsetup
        interactive = rcsetup.interactive_bk
    custom = backend.startswith("module://") and "inline" not in backend      # a custom backend: try it
    return backend in {b.lower() for b in interactive} or custom


class ManualControl:
    """A window in which the keyboard drives a World: ``press(key)`` runs the key's action.

    ``repeat`` physics steps of 0.1 s a key press (a forward press moves 4 x 3 cm by default);
    ``target``: a region label; reaching it says so in the status line and in ``reached``.
    """

    def __init__(self, world: World, target=None, repeat: int = 4, arcs: int = 8):
        import matplotlib.pyplot as plt
        check_range("play", "repeat", repeat, 1, 100, integer=True)
        self.world, self.repeat = world, repeat
        self.target = None if target is None else world.map.region(target).label
        self.memory = TurnedAngle(arcs)
        self.trajectory, self.steps, self.reached, self.last = [world.pose], 0, False, "press a key"
        self._region = world.region
        self.figure = plt.figure("navmem play", figsize=(8.5, 4.8))
        manager = getattr(self.figure.canvas, "manager", None)
        if manager is not None and getattr(manager, "key_press_handler_id", None) is not None:
            self.figure.canvas.mpl_disconnect(manager.key_press_handler_id)   # no 's' saves, 'q' quits...
        ax = self.figure.add_axes((0, 0.2, 1, 0.8))
        ax.set_axis_off()
        self.image = ax.imshow(self.frame())
        self.text = self.figure.text(0.02, 0.02, self.status(), fontsize=9, va="bottom", linespacing=1.5)
        self.figure.canvas.mpl_connect("key_press_event", lambda event: self.press(event.key))

    def status(self) -> str:
        """The status lines under the cameras: what was pressed, where the robot is, what it senses."""
        reg, c = self.world.region, self.world.class_of_contact
        where = f"region {reg.label} ({reg.kind.replace('_', '-')})" if reg else "between regions"
        goal = "" if self.target is None else (f", target {self.target}" + (": reached!" if self.reached else ""))
        return (f"{self.last}; step {self.steps}; {where}{goal}\n"
                f"class of contact {c} ({CONTACT_CLASSES[c]}); turned angle "
                f"{math.degrees(self.memory.angle):+.0f} deg since the region was entered "
                f"(class {self.memory.class_of_turned_angle} of {self.memory.arcs})\n"
                "keys: arrows or w a s d, q e curves, r new pose, escape quits")

    def frame(self) -> np.ndarray:
        """The picture now: top view with the trajectory, both cameras and their 10x10 reductions."""
        return np.asarray(robot_frame(self.world, self.world.see(), self.trajectory, ""))

    def press(self, key) -> str | None:
        """What a key does (the window calls this on every key press); returns the action run, if any."""
        import matplotlib.pyplot as plt
        if key == "escape":
            plt.close(self.figure)
            return None
        action = PLAY_KEYS.get(key)
        if key in ("backspace", "r"):
            self.world.reset()
            self.memory.reset()
            self.trajectory, self._region, self.last = [self.world.pose], self.world.region, "a new pose"
        elif action is None:
            self.last = f"key {key!r} does nothing"
        else:
            for _ in range(self.repeat):
                step = self.world.step(action)
                self.steps += 1
                self.memory.update(step.rotation)
                self.trajectory.append(step.pose)
                if self.world.region is not self._region:          # a new region: its memory starts at zero
                    self._region = self.world.region
                    self.memory.reset()
            self.reached = self.reached or (self.world.region is not None and self.world.region.label == self.target)
            self.last = f"{key}: {action}" + (" (blocked by a wall)" if step.blocked else "")
        self.image.set_data(self.frame())
        self.text.set_text(self.status())
        self.figure.canvas.draw_idle()
        return action


def play(map="paper", pose=None, target=None, repeat: int = 4, seed: int = 0, show: bool = True) -> ManualControl:
    """Drive the robot by hand on ``map``: a window, the keyboard (see the module's docstring).

    pose: (x [m], y [m], theta [rad]) or a random free pose from ``seed``; target: a region label.
    With show=True it blocks until the window is closed, and needs a display (an interactive
    matplotlib backend): without one it raises NavmemError rather than showing nothing.
    """
    import matplotlib
    import matplotlib.pyplot as plt
    if show and not interactive_backend():
        raise NavmemError(f"play needs a window, but matplotlib's backend is {matplotlib.get_backend()!r} (no "
                          "display?): run it on a desktop, or set MPLBACKEND to an interactive one (e.g. TkAgg)")
    world = World(map, pose=pose, seed=seed)
    control = ManualControl(world, target, repeat)
    if show:
        plt.show()
    return control
