"""Test set-up: a non-interactive plotting backend, set here and never in the library, and
property tests that draw the same examples on every run (set HYPOTHESIS_PROFILE=explore
for fresh random ones)."""
import os

from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

settings.register_profile("repeatable", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
