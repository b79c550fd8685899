"""Test-wide settings: which Hypothesis profile the property tests run under, and Ctrl-C.

``ROUGHPLAN_HYPOTHESIS_PROFILE=fixed`` (what ``scripts/test.sh`` and so CI set) draws every
property test's examples from a fixed seed, so the same code gets the same verdict on every run;
``random`` (the default of a plain ``pytest``) draws fresh examples each run.
"""

from __future__ import annotations

import os
import signal

from hypothesis import settings

# A test run started with SIGINT ignored (a background job of a non-interactive shell is
# started so) would hand that on to every subprocess it starts, and the Ctrl-C tests' children
# would then never see their SIGINT. Take it back: a Python handler here is reset to the
# default in a child at exec, where Python installs its own.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

settings.register_profile("fixed", derandomize=True, database=None)
settings.register_profile("random")

_profile = os.environ.get("ROUGHPLAN_HYPOTHESIS_PROFILE", "random")
if _profile not in ("fixed", "random"):
    raise ValueError(
        f"ROUGHPLAN_HYPOTHESIS_PROFILE={_profile!r}: expected 'fixed' or 'random'"
    )
settings.load_profile(_profile)
