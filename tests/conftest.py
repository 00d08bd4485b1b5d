"""Shared fixtures for the unit tests."""

from __future__ import annotations

import pytest

from coverage_ctrl import Region

from _helpers import REGIONS, make_region


@pytest.fixture(params=sorted(REGIONS))
def region(request) -> Region:
    return make_region(request.param)
