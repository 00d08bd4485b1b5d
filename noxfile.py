"""Developer sessions: ``nox -s tests``, ``nox -s verify``, ``nox -s lint``, ``nox -s docs``, ``nox -s bench``,
``nox -s ledger``."""

from __future__ import annotations

import nox

nox.options.sessions = ["lint", "tests"]
nox.options.reuse_existing_virtualenvs = True


@nox.session
def tests(session: nox.Session) -> None:
    """Unit tests, doctests and property tests."""
    session.install("-e", ".[dev]")
    session.run("pytest", *session.posargs)


@nox.session
def verify(session: nox.Session) -> None:
    """The CI gate: the properties, the mutants and the scenario suite through ``coverage-ctrl verify``
    (ci profile); writes reports/verify/. The properties run once, here: ``properties/`` mirrors the same
    catalogue as pytest tests, and what it holds beyond the catalogue (the clip kernels' differential
    property, the near-degenerate geometry's explicit examples and exact-rational regressions) runs in
    the test command (``python -m pytest``, whose testpaths include ``properties/``; ``nox -s tests``),
    as do the unit tests. ``nox -s verify -- --quick`` passes options on to ``coverage-ctrl verify``."""
    session.install("-e", ".[dev]")
    env = {"HYPOTHESIS_PROFILE": "ci"}
    session.run("coverage-ctrl", "verify", "--profile", "ci", "--out", "reports/verify", *session.posargs, env=env)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff over the whole tree."""
    session.install("ruff")
    session.run("ruff", "check", ".")


@nox.session
def docs(session: nox.Session) -> None:
    """The documentation site from docs/ and the docstrings (mkdocs.yml), warnings as errors; writes site/."""
    session.install("-e", ".[docs]")
    session.run("mkdocs", "build", "--strict", *session.posargs)


@nox.session
def bench(session: nox.Session) -> None:
    """Speed, quality and robustness suites; writes reports/bench/ (its CSVs are tracked, and the docs'
    tables are written from them) and reports/report.html. ``nox -s bench -- --quick`` (CI) runs the
    reduced suites into reports/bench-quick/ and reports/report-quick.html instead, leaving the tracked
    files and the docs' tables, which quote the full suites, as they are."""
    session.install("-e", ".[dev]")
    if "--quick" in session.posargs:
        out = ["--quick", "--out", "reports/bench-quick"]
        report = ["--bench", "reports/bench-quick", "--out", "reports/report-quick.html"]
    else:
        out, report = [], []
    session.run("python", "benchmarks/run.py", *out)
    session.run("python", "benchmarks/quality.py", *out)
    session.run("python", "benchmarks/robustness.py", *out)
    if "--quick" in session.posargs:  # the full basin study is the ledger's (nox -s ledger)
        session.run("python", "benchmarks/basin.py", "--quick")
    session.run("coverage-ctrl", "report", *report)  # verify and bench in one page


@nox.session
def ledger(session: nox.Session) -> None:
    """The claims ledger's slow experiments (small dt, long horizons) and the basin study; writes reports/ledger/
    and the docs' claims, simulation and audit blocks (``nox -s ledger -- --only sliding_slow`` for one
    experiment, without the basin study)."""
    session.install("-e", ".[dev]")
    if not session.posargs:  # the basin study (about 15 minutes on two cores), then the ledger that quotes it
        session.run("python", "benchmarks/basin.py", "--scheduler", "local")
    session.run("python", "benchmarks/ledger.py", *session.posargs)
