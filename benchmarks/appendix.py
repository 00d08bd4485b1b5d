"""The paper's printed Appendix A against finite differences: every deviation alone and all three.

``python benchmarks/appendix.py`` runs the grid of ``tests/test_gradients.py`` (4 regions x
{uniform, Gaussian mixture} x N in {2, 5, 12, 30}, the same seeded agents), compares each
variant of :func:`~coverage_ctrl.blf_gradient` (``coverage_ctrl.paper.ledger.APPENDIX_VARIANTS``)
with fourth-order central differences, and writes ``reports/ledger/appendix.csv`` (tracked) and
the appendix table of ``docs/ledger.md``. ``tests/test_gradients.py`` recomputes every number from
the same grid and checks it against the stored file, and the page against the file, so the prose
cannot drift from the runs. About a minute.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))  # the grid is defined once, in tests/_helpers.py

from coverage_ctrl import tessellate  # noqa: E402
from coverage_ctrl._common.atomic import write_csv  # noqa: E402
from coverage_ctrl.analysis import checks  # noqa: E402
from coverage_ctrl.paper.ledger import appendix_errors, appendix_table  # noqa: E402

from _helpers import REGIONS, agents, density_for, make_region  # noqa: E402
from doc_blocks import write_block  # noqa: E402

OUT = HERE.parent / "reports" / "ledger" / "appendix.csv"
GRID = [(name, kind, n) for name in sorted(REGIONS) for kind in ("uniform", "gmm") for n in (2, 5, 12, 30)]


def case_rows(name: str, kind: str, n: int) -> list[dict]:
    region = make_region(name)
    density = density_for(kind, region)
    z = agents(region, n, seed=n)
    errors = appendix_errors(tessellate(z, region, density), checks.fd_blf_gradient(z, region, density))
    return [{"region": name, "density": kind, "n": n, "variant": label, "error": err} for label, err in errors.items()]


def main() -> int:
    frame = pd.DataFrame([row for case in GRID for row in case_rows(*case)])
    write_csv(OUT, frame)
    write_block("appendix-table", appendix_table(frame))
    print(appendix_table(frame))
    print(f"wrote {OUT} and the appendix table of docs/ledger.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
