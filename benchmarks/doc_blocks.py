"""Where each generated block of the documentation lives, and the one function that writes it.

A block is the text between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` in a page under
``docs/`` (:func:`coverage_ctrl.paper.ledger.replace_readme_block` and
:func:`~coverage_ctrl.paper.ledger.readme_block` read and write it). Every script that writes a
block and every test that compares one with its source finds the page here, so a block moves by
one line of :data:`PAGES`.
"""

from __future__ import annotations

from pathlib import Path

from coverage_ctrl.paper.ledger import readme_block, replace_readme_block

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: Block name -> the docs page that holds it (and the script that writes it).
PAGES: dict[str, Path] = {
    "claims-table": DOCS / "ledger.md",  # benchmarks/ledger.py (nox -s ledger)
    "appendix-table": DOCS / "ledger.md",  # benchmarks/appendix.py
    "simulation-table": DOCS / "controllers.md",  # benchmarks/ledger.py
    "audit-summary": DOCS / "cli.md",  # benchmarks/ledger.py
    "deep-run": DOCS / "geometry.md",  # benchmarks/deep_partition.py
    "quality-table": DOCS / "benchmarks.md",  # benchmarks/quality.py
    "robustness-table": DOCS / "benchmarks.md",  # benchmarks/robustness.py --docs / --table-only
    "robustness-study-table": DOCS / "benchmarks.md",  # benchmarks/robustness.py --study --docs / --table-only
    "speed-table": DOCS / "benchmarks.md",  # benchmarks/run.py
    "versus": DOCS / "benchmarks.md",  # benchmarks/versus.py
    "robotarium-solvers": DOCS / "controllers.md",  # benchmarks/robotarium_peer.py
    "robotarium-parity": DOCS / "controllers.md",  # benchmarks/robotarium_peer.py
    "robotarium-runs": DOCS / "controllers.md",  # benchmarks/robotarium_peer.py
    "tracking-runs": DOCS / "controllers.md",  # benchmarks/tracking.py
    "fast-path": DOCS / "benchmarks.md",  # benchmarks/fast_path.py
}


def page(name: str) -> Path:
    """The docs page that holds block ``name``."""
    return PAGES[name]


def block(name: str) -> str | None:
    """The text of block ``name`` on its page (None if the markers are absent)."""
    return readme_block(PAGES[name], name)


def write_block(name: str, text: str) -> Path:
    """Write ``text`` into block ``name`` on its page (atomically); raise if the markers are absent."""
    path = PAGES[name]
    if not replace_readme_block(path, name, text.rstrip("\n")):
        raise ValueError(f"{path} has no <!-- {name}:begin --> ... <!-- {name}:end --> markers")
    return path
