"""``python -m coverage_ctrl`` is ``coverage-ctrl``."""

from .apps.cli import main

raise SystemExit(main())
