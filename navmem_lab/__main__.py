"""`python -m navmem_lab ...`: the `navmem` command line."""

import signal
import sys

from navmem_lab.cli import main

code = main()
# The command has finished and said so: a Ctrl-C now, while the interpreter waits for the worker
# processes to exit, must not kill it by the signal (exit status -2) after its work is written.
signal.signal(signal.SIGINT, signal.SIG_IGN)
sys.exit(code)
