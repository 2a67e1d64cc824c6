"""Hypothesis for the property tests, with the suite's profiles loaded first: "repeatable" (the same
examples every run, no database; the default) or HYPOTHESIS_PROFILE=explore for fresh random ones.
The files with property tests import given, settings and st from here, so that the profile holds
however they are collected (a grading run, --impl, leaves hypothesis unimported until one is)."""
import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

settings.register_profile("repeatable", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))

__all__ = ["HealthCheck", "given", "settings", "st"]
