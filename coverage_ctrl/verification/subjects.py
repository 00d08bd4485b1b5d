"""Everything the gate checks, in one place: the reference controllers and core math, the
baselines, and the mutants.

* :data:`REFERENCE`: the paper's controller (sign and sigmoid switching) and the core math
  (tessellation, centroid Jacobian, BLF gradient); a violation by any of them fails the gate.
* :data:`BASELINES`: the predecessor's law (clipped, unclipped, with a CBF filter) and
  Lloyd's integrator, checked against their own claims and reported, never gating.
* :data:`MUTANTS`: deliberately broken variants (their implementations are in
  :mod:`~coverage_ctrl.verification.mutants`), each aimed at the property meant to catch it;
  ``verify`` fails unless every one is caught.
"""

from __future__ import annotations

from functools import partial

from ..controllers import BLFController, LloydIntegrator, NaiveClip, UnsaturatedUnicycle
from ..sweep import ScaledController
from .core import Subject
from .mutants import MUTANTS

__all__ = ["BASELINES", "MUTANTS", "REFERENCE"]

#: The gating subjects: the paper's controller and the core math.
REFERENCE: dict[str, Subject] = {s.name: s for s in (
    Subject("core-math", reference=True, note="tessellation, centroid Jacobian, BLF gradient"),
    Subject("blf-sign", controller=BLFController, reference=True, note="eq. (11), sign switching"),
    Subject("blf-sigmoid", controller=partial(BLFController, switching="sigmoid", eps=1e-3),
            reference=True, note="eq. (11), s(x) = x / (|x| + eps)"),
)}
#: The baselines: checked against their own claims, reported, not gating.
BASELINES: dict[str, Subject] = {s.name: s for s in (
    Subject("naive-clip", controller=partial(NaiveClip, 1.0), note="predecessor's law clipped to +-w_max"),
    Subject("unsaturated", controller=partial(UnsaturatedUnicycle, 1.0), note="predecessor [3], no bound"),
    Subject("lloyd", controller=partial(LloydIntegrator, 1.0), note="integrator Lloyd, eq. (9)"),
    Subject("cbf-predecessor", controller=partial(ScaledController, "cbf-predecessor"),
            note="predecessor's law, CBF filter (the sweep's gain and alpha per scenario)"),
)}
