"""Hypothesis property tests (a package, so that its conftest does not clash with tests/)."""
