"""``python -m coverage_ctrl`` is ``coverage-ctrl``."""

from .cli import main

raise SystemExit(main())
