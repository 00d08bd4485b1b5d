"""Hypothesis profiles for the property tests: ``dev`` (default), ``ci``, ``deep``.

Choose with ``HYPOTHESIS_PROFILE=ci pytest properties`` (``nox -s verify`` does).
"""

from __future__ import annotations

import os

from hypothesis import settings

from coverage_ctrl.verification import register_profiles

register_profiles()
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))
