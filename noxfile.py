"""Developer sessions: ``nox -s tests``, ``nox -s lint``, ``nox -s bench``."""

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
    """The CI gate: unit tests, properties (ci profile), mutants, scenario suite; writes reports/verify/."""
    session.install("-e", ".[dev]")
    env = {"HYPOTHESIS_PROFILE": "ci"}
    session.run("pytest", "-q", "-p", "no:cacheprovider", *session.posargs, env=env)
    session.run("coverage-ctrl", "verify", "--profile", "ci", "--out", "reports/verify", env=env)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff over the whole tree."""
    session.install("ruff")
    session.run("ruff", "check", ".")


@nox.session
def bench(session: nox.Session) -> None:
    """Speed, quality and robustness suites; writes reports/bench/ (``nox -s bench -- --quick`` for CI)."""
    session.install("-e", ".[dev]")
    quick = ["--quick"] if "--quick" in session.posargs else []
    session.run("python", "benchmarks/run.py", *quick)
    session.run("python", "benchmarks/quality.py", *quick)
    session.run("python", "benchmarks/robustness.py", *quick)
