"""Test configuration: CI runs hypothesis derandomized, so a landing never hinges on luck.

Locally hypothesis explores fresh examples (and keeps failures in .hypothesis/).
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("fuzz", max_examples=3000)  # a long local run: HYPOTHESIS_PROFILE=fuzz
if os.environ.get("CI"):
    settings.load_profile("ci")
elif os.environ.get("HYPOTHESIS_PROFILE"):
    settings.load_profile(os.environ["HYPOTHESIS_PROFILE"])
