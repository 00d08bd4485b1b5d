"""Options for the benchmark suites: ``--quick`` runs a reduced grid for CI."""

from __future__ import annotations

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--quick", action="store_true", help="reduced grid (small N only)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if not config.getoption("--quick"):
        return
    skip = pytest.mark.skip(reason="--quick: N > 1000 skipped")
    for item in items:
        n = getattr(item, "callspec", None) and item.callspec.params.get("n")
        if n and n > 1000:
            item.add_marker(skip)
