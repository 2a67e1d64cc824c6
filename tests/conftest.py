"""Test set-up: a non-interactive plotting backend, set here and never in the library."""
import os

os.environ.setdefault("MPLBACKEND", "Agg")
