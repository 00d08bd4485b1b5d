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

from ..simulation.registry import CONTROLLERS, ControllerSpec
from .core import Subject
from .mutants import MUTANTS

__all__ = ["BASELINES", "MUTANTS", "REFERENCE", "registered_subjects"]


def registered_subjects(role: str) -> dict[str, Subject]:
    """The verifier's subjects of ``role`` (``"reference"`` or ``"baseline"``): every registered
    controller (:data:`coverage_ctrl.simulation.registry.CONTROLLERS`) with that role and a ``verify`` factory.

    Parameters
    ----------
    role : {"reference", "baseline"}
        Which registered controllers to gather.

    Examples
    --------
    >>> list(registered_subjects("reference"))
    ['blf-sign', 'blf-sigmoid']
    """
    specs: list[ControllerSpec] = [c for c in CONTROLLERS.values() if c.role == role and c.verify is not None]
    return {c.name: Subject(c.name, controller=c.verifier(), reference=role == "reference", note=c.note) for c in specs}


#: The gating subjects: the paper's controller and the core math.
REFERENCE: dict[str, Subject] = {
    "core-math": Subject("core-math", reference=True, note="tessellation, centroid Jacobian, BLF gradient"),
    **registered_subjects("reference"),
}
#: The baselines: checked against their own claims, reported, not gating.
BASELINES: dict[str, Subject] = registered_subjects("baseline")
