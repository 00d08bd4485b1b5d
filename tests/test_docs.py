"""The documentation: README.md is a front door into docs/, every generated block lives on the docs
page benchmarks/doc_blocks.py names, and the worked user controller passes the verifier."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
QUICK_START = """```bash
python -m venv .venv && . .venv/bin/activate
python -m pip install -e ".[dev]"
python -m pytest
```"""


def _doc_blocks():
    if str(ROOT / "benchmarks") not in sys.path:
        sys.path.insert(0, str(ROOT / "benchmarks"))
    import doc_blocks

    return doc_blocks


def test_readme_is_a_short_front_door_with_the_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 150
    assert QUICK_START in readme  # CI runs the README's test command (.ci/run)
    assert "<!--" not in readme  # the generated blocks live in docs/
    for cmd in ("coverage-ctrl reproduce paper", "coverage-ctrl verify", "coverage-ctrl sweep benchmarks/sweeps/smoke.toml"):
        assert cmd in readme, cmd


@pytest.mark.parametrize("page", ["README.md", *sorted(str(p.relative_to(ROOT)) for p in DOCS.rglob("*.md"))])
def test_relative_links_point_at_files_that_exist(page):
    path = ROOT / page
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text(encoding="utf-8")):
        if "://" in target:
            continue
        assert (path.parent / target).exists(), f"{page} links to {target}, which does not exist"


def test_every_generated_block_is_on_its_docs_page_once():
    blocks = _doc_blocks()
    found = {}
    for page in DOCS.rglob("*.md"):
        for name in re.findall(r"<!-- ([a-z-]+):begin -->", page.read_text(encoding="utf-8")):
            found.setdefault(name, []).append(page)
    assert found == {name: [page] for name, page in blocks.PAGES.items()}
    for name in blocks.PAGES:
        assert blocks.block(name), name  # markers in order, text between them


def test_a_block_written_to_a_page_without_its_markers_is_an_error(tmp_path, monkeypatch):
    blocks = _doc_blocks()
    page = tmp_path / "page.md"
    page.write_text("no markers here\n", encoding="utf-8")
    monkeypatch.setitem(blocks.PAGES, "quality-table", page)
    with pytest.raises(ValueError, match="no <!-- quality-table:begin -->"):
        blocks.write_block("quality-table", "| a |")


def test_the_worked_user_controller_passes_the_verifier(tmp_path, monkeypatch, capsys):
    # docs/controllers.md: "coverage-ctrl verify --controller soft_blf:make --profile dev --no-scenarios",
    # run from the folder that holds soft_blf.py (a copy, so that Hypothesis' database stays out of docs/;
    # fewer examples here, for speed)
    import shutil

    from coverage_ctrl.apps.cli import main

    work = tmp_path / "user"
    work.mkdir()
    shutil.copy(DOCS / "examples" / "soft_blf.py", work)
    monkeypatch.chdir(work)
    rc = main(["verify", "--controller", "soft_blf:make", "--profile", "dev", "--max-examples", "6",
               "--shrink-seconds", "2", "--fail-fast", "--no-scenarios", "--no-progress", "--out",
               str(tmp_path / "verify")])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert out.rstrip().splitlines()[-1].startswith("PASS")
    assert "--controller soft_blf:make --profile dev --no-scenarios" in (DOCS / "controllers.md").read_text()


def test_the_worked_controller_reaches_a_sweep_through_its_plugin(tmp_path, monkeypatch, capsys):
    # docs/controllers.md: "coverage-ctrl sweep my_sweep.toml --out runs/mine --plugin soft_blf_plugin"
    import shutil

    from coverage_ctrl.apps.cli import main
    from coverage_ctrl.simulation.registry import CONTROLLERS

    work = tmp_path / "user"
    work.mkdir()
    for name in ("soft_blf.py", "soft_blf_plugin.py"):
        shutil.copy(DOCS / "examples" / name, work)
    (work / "my_sweep.toml").write_text('duration = 1.0\n[grid]\ncontrollers = ["soft-blf"]\n')
    monkeypatch.chdir(work)
    monkeypatch.syspath_prepend(str(work))
    try:
        rc = main(["sweep", "my_sweep.toml", "--out", str(work / "runs"), "--plugin", "soft_blf_plugin",
                   "--workers", "1", "--no-progress"])
    finally:
        CONTROLLERS.pop("soft-blf", None)
    assert rc == 0, capsys.readouterr().err
    assert "--plugin soft_blf_plugin" in (DOCS / "controllers.md").read_text()
