"""Shared fixtures for the unit tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from coverage_ctrl import Region

from _helpers import REGIONS, make_region

# the benchmark scripts import their siblings (doc_blocks) as scripts do: tests that import them need the folder
_BENCHMARKS = str(Path(__file__).resolve().parents[1] / "benchmarks")
if _BENCHMARKS not in sys.path:
    sys.path.append(_BENCHMARKS)


@pytest.fixture(params=sorted(REGIONS))
def region(request) -> Region:
    return make_region(request.param)
