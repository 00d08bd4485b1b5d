"""Hypothesis profiles: ``dev`` (fast), ``ci`` (no deadline; ``verify`` within 15 minutes on 2
cores), ``deep`` (many random examples, for long runs and exploration).

``dev`` and ``ci`` are derandomised so that the test command and the gate give the
same verdict on every run; new random draws come from ``deep``. (Hypothesis >= 6.131 also
draws constants found in the loaded local modules, so one test run alone and the same test
inside the whole suite can see different examples: issue 25's CI failed on an example that
the test alone never drew. Every such find is kept as an explicit ``@example``.)

``register_profiles()`` is idempotent; the conftest of ``properties/`` calls it and
loads ``$HYPOTHESIS_PROFILE`` (default ``dev``).
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

__all__ = ["PROFILES", "register_profiles"]

_SLOW_OK = [HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large]

PROFILES = {
    "dev": dict(max_examples=15, deadline=None, derandomize=True, suppress_health_check=_SLOW_OK),
    "ci": dict(max_examples=100, deadline=None, derandomize=True, database=None, print_blob=True,
               suppress_health_check=_SLOW_OK),
    "deep": dict(max_examples=1000, deadline=None, suppress_health_check=_SLOW_OK),
}


def register_profiles() -> None:
    """Register :data:`PROFILES` with Hypothesis (without loading any of them).

    Examples
    --------
    >>> register_profiles()
    >>> ci = settings.get_profile("ci")
    >>> ci.max_examples, ci.derandomize, settings.get_profile("deep").max_examples
    (100, True, 1000)
    """
    for name, kw in PROFILES.items():
        settings.register_profile(name, **kw)
