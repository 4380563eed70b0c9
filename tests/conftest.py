"""Test configuration: CI runs hypothesis derandomized, so a landing never hinges on luck.

Locally hypothesis explores fresh examples (and keeps failures in .hypothesis/).
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
