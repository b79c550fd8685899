"""Test-wide settings: which Hypothesis profile the property tests run under.

``ROUGHPLAN_HYPOTHESIS_PROFILE=fixed`` (what ``scripts/test.sh`` and so CI set) draws every
property test's examples from a fixed seed, so the same code gets the same verdict on every run;
``random`` (the default of a plain ``pytest``) draws fresh examples each run.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("fixed", derandomize=True, database=None)
settings.register_profile("random")

_profile = os.environ.get("ROUGHPLAN_HYPOTHESIS_PROFILE", "random")
if _profile not in ("fixed", "random"):
    raise ValueError(
        f"ROUGHPLAN_HYPOTHESIS_PROFILE={_profile!r}: expected 'fixed' or 'random'"
    )
settings.load_profile(_profile)
