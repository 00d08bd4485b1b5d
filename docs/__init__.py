"""The documentation pages (Markdown) and their doctest support; a package only so that pytest
names docs/conftest.py ``docs.conftest``, apart from tests/conftest.py."""
