"""navmem_lab.starting: a Ctrl-C to the `navmem` command before its main() runs is one line and 130.

Importing the lab takes a second or so (numpy, matplotlib, every module): a Ctrl-C then would print a
traceback from the middle of some import. When the lab is imported by the command (its console
script, or ``python -m navmem_lab``), this module, imported first, makes that Ctrl-C one line on
stderr and exit status 130, as main() does for one that comes later. Imported as a library (a
REPL, a script, the tests), it changes nothing.

Uses from navmem.py: nothing (it runs before navmem is imported).
"""

import os
import sys


def _interrupted_while_starting(kind, value, tb, default=sys.excepthook):
    """sys.excepthook of the command while it starts: a KeyboardInterrupt is one line and exit 130."""
    if not issubclass(kind, KeyboardInterrupt):
        return default(kind, value, tb)
    print("navmem: interrupted while starting; nothing was done", file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(130)


def _is_the_command(argv) -> bool:
    """Is this process the `navmem` command? ``python -m navmem_lab`` shows "-m" while the package
    imports; the console script shows its own path."""
    return argv[:1] == ["-m"] or (bool(argv) and os.path.basename(argv[0]).split(".")[0] == "navmem")


if _is_the_command(sys.argv):
    sys.excepthook = _interrupted_while_starting
