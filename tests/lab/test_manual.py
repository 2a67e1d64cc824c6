"""navmem_lab.manual: `navmem play`, driven by scripted key events on the Agg backend."""
import math

import matplotlib.pyplot as plt
import pytest
from helpers import cli
from matplotlib.backend_bases import KeyEvent

import navmem
import navmem_lab as lab


def press(control, key):
    """A key press as the window delivers it: through the canvas's own event machinery."""
    canvas = control.figure.canvas
    canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", canvas, key))


def test_keys_drive_the_robot_as_the_actions_do():
    start = (1.0, 1.0, 0.0)
    control = lab.play("paper", pose=start, target="2", repeat=4, show=False)
    by_hand = navmem.World("paper", pose=start)
    for key in ["up"] * 10 + ["left"] * 3 + ["q", "x", "down"]:
        press(control, key)
        if key in lab.PLAY_KEYS:
            for _ in range(4):
                by_hand.step(lab.PLAY_KEYS[key])
    assert control.world.pose == by_hand.pose and control.steps == 4 * 15
    assert control.reached and control.world.region.label == "2"              # 1.2 m east: into region 2
    assert "key 'x' does nothing" not in control.text.get_text()             # the last key was "down"
    assert "down: back" in control.text.get_text() and "target 2: reached!" in control.text.get_text()
    assert len(control.trajectory) == 61
    turned = control.memory.angle                                           # since region 2 was entered
    assert -math.pi < turned < math.pi
    press(control, "r")
    assert control.trajectory == [control.world.pose] and control.memory.angle == 0.0
    press(control, "escape")
    assert not plt.fignum_exists(control.figure.number)


def test_play_without_a_display_is_one_line_not_a_silent_nothing(monkeypatch):
    monkeypatch.setattr(lab.manual, "interactive_backend", lambda: False)
    code, out, err = cli("play", "--map", "loop")
    assert code == 1 and err.startswith("navmem: error: play needs a window") and len(err.splitlines()) == 1
    with pytest.raises(navmem.NavmemError, match="repeat = 0"):
        lab.play("loop", repeat=0, show=False)
