"""What every tutorial sets up, in one place, so that each one opens with its idea::

    from tutorial import OUT, budget, save

TUTORIALS
    This folder (in a checkout of navmem, ``tutorials/``).
OUT
    The folder a tutorial writes its figures into: ``$NAVMEM_OUT``, or ``tutorials/output/``.
budget(small=..., full=..., test=...)
    A size chosen by ``NAVMEM_BUDGET``: ``small`` (the default: seconds, to see every step work),
    ``full`` (the paper's sizes: minutes, the figures the text quotes) or ``test`` (what the test
    suite runs: the least that still runs every cell; ``small``'s size where none is given).
save(fig, name)
    Write a matplotlib figure into OUT, close it, and say where it went.

A tutorial run as a script (``python tutorials/t01_world.py``) or opened as a notebook from this
folder finds this file beside it.
"""

import os
from pathlib import Path

BUDGETS = ("small", "full", "test")
BUDGET = os.environ.get("NAVMEM_BUDGET", "small")
if BUDGET not in BUDGETS:
    raise SystemExit(f"NAVMEM_BUDGET={BUDGET!r}: use 'small' (the default), 'full' or 'test'")
FULL = BUDGET == "full"

TUTORIALS = Path(__file__).resolve().parent          # this folder: tutorials/ of a checkout
OUT = Path(os.environ.get("NAVMEM_OUT") or TUTORIALS / "output")
OUT.mkdir(parents=True, exist_ok=True)


def budget(small, full, test=None):
    """The size of the budget the tutorial runs on: ``full`` for the paper's, ``test`` for the test
    suite's (``small`` if it gives none), ``small`` otherwise."""
    if BUDGET == "full":
        return full
    if BUDGET == "test" and test is not None:
        return test
    return small


def save(fig, name: str) -> Path:
    """Write a figure into OUT as ``name``, close it and print where it went."""
    import matplotlib.pyplot as plt
    path = OUT / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)
    return path
