"""`python -m navmem_lab ...`: the `navmem` command line."""

import sys

from navmem_lab.cli import main

sys.exit(main())
