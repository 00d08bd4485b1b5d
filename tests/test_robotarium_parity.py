"""Parity with the Robotarium's own barrier certificates (``rps``, MIT; needs ``robotarium-python-simulator`` and
its ``cvxopt``, in the dev extra): 250 random states in its units, both of its certificates.

What must hold: our QP is solved on every state and is the optimum (never a worse objective than the
peer's, and within 1e-6 of a tight cvxopt solve), so that every difference from the peer is the peer's
loose solver (reltol and feastol 1e-2, 50 iterations); those differences stay within what such a
tolerance gives (measured, with the peer's violations of its own constraints, in
``reports/robotarium/parity.md``: ``python benchmarks/robotarium_peer.py``)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

# found, not imported: the peer runs in its own process (see rows)
for _module, _package in (("rps", "robotarium-python-simulator"), ("cvxopt", "cvxopt")):
    if importlib.util.find_spec(_module) is None:
        pytest.skip(f"{_package} is not installed (the dev extra installs it)", allow_module_level=True)

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "robotarium_peer.py"


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    # in a process of its own: the peer's cvxopt loads its own OpenBLAS and thread pool, which must not sit in the
    # test process while other tests time their runs
    out = tmp_path_factory.mktemp("parity")
    subprocess.run([sys.executable, str(BENCH), "--parity-only", "250", "--out", str(out)], check=True)
    return list(pd.read_csv(out / "parity.csv").itertuples(index=False))


def test_enough_states_with_active_constraints(rows):
    assert len(rows) >= 200
    assert sum(r.si_changed for r in rows) >= 100  # the certificate changed the input: not a trivial comparison
    assert {r.ours_status for r in rows} == {"solved/solved"}


def test_ours_is_the_optimum_of_the_same_qp(rows):
    assert max(r.si_tight_diff for r in rows) < 1e-7
    assert min(r.si_peer_excess for r in rows) > -1e-9  # the peer is never better than the optimum


def test_the_differences_are_the_peers_loose_tolerances(rows):
    # the peer stops once its objective is within reltol |f*| + abstol of the optimum: every state is
    assert max(r.si_peer_gap for r in rows) <= 1.0
    assert max(r.si_max_diff for r in rows) > 1e-4  # and they do differ: the comparison can see the tolerance
    assert max(r.uni_v_diff for r in rows) > 1e-4 and max(r.uni_omega_diff for r in rows) > 1e-3


def test_the_peer_stays_within_its_own_constraints_here(rows):
    # its interior point stops early but inside: measured, not promised (its status is never read)
    assert max(r.si_peer_violation for r in rows) < 1e-2
