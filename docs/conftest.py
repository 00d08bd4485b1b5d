"""The docs pages' doctests (``--doctest-glob=docs/*.md``) import the examples in ``docs/examples/``."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "examples"))
