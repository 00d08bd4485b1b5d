"""Developer sessions: ``nox -s tests``, ``nox -s lint``, ``nox -s bench``, ``nox -s ledger``."""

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
    """The CI gate: the property tests (ci profile), then mutants, properties and the scenario suite
    through ``coverage-ctrl verify``; writes reports/verify/. The unit tests are ``nox -s tests``
    (rerunning them all under the ci profile took 15 of this session's 26 minutes)."""
    session.install("-e", ".[dev]")
    env = {"HYPOTHESIS_PROFILE": "ci"}
    session.run("pytest", "-q", "-p", "no:cacheprovider", "properties", *session.posargs, env=env)
    session.run("coverage-ctrl", "verify", "--profile", "ci", "--out", "reports/verify", env=env)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff over the whole tree."""
    session.install("ruff")
    session.run("ruff", "check", ".")


@nox.session
def bench(session: nox.Session) -> None:
    """Speed, quality and robustness suites; writes reports/bench/ and reports/report.html
    (``nox -s bench -- --quick`` for CI)."""
    session.install("-e", ".[dev]")
    quick = ["--quick"] if "--quick" in session.posargs else []
    session.run("python", "benchmarks/run.py", *quick)
    session.run("python", "benchmarks/quality.py", *quick)
    session.run("python", "benchmarks/robustness.py", *quick)
    session.run("coverage-ctrl", "report")  # reports/report.html: verify and bench in one page


@nox.session
def ledger(session: nox.Session) -> None:
    """The claims ledger's slow experiments (small dt, long horizons); writes reports/ledger/ and the
    README's claims table (``nox -s ledger -- --only sliding_slow`` for one experiment)."""
    session.install("-e", ".[dev]")
    session.run("python", "benchmarks/ledger.py", *session.posargs)
