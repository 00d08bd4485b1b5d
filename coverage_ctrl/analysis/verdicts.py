"""The harness's verdicts, in one place: what each means and the exit status it gives.

``verify``, ``audit`` and the HTML report each end in one :class:`Verdict`; the command line
exits with its :attr:`~Verdict.exit_code` and prints its :attr:`~Verdict.message`.
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["Verdict"]


class Verdict(StrEnum):
    """A verdict of the gate, an audit or a report (a ``str``: ``Verdict.PASS == "PASS"``).

    Examples
    --------
    >>> Verdict.FAIL.exit_code, Verdict.FAIL.message
    (1, 'a claim was violated')
    >>> Verdict("PASS").is_pass, str(Verdict.INCONCLUSIVE)
    (True, 'INCONCLUSIVE')
    >>> [v.exit_code for v in Verdict]
    [0, 1, 3, 3, 3]
    """

    PASS = "PASS"
    FAIL = "FAIL"
    ERROR = "ERROR"
    INCONCLUSIVE = "INCONCLUSIVE"
    UNKNOWN = "UNKNOWN"

    @property
    def exit_code(self) -> int:
        """The command line's exit status: 0 PASS, 1 FAIL, 3 otherwise (2 is a usage error, never a verdict)."""
        return {"PASS": 0, "FAIL": 1}.get(self.value, 3)

    @property
    def message(self) -> str:
        """What the verdict says, in a few words."""
        return _MESSAGES[self.value]

    @property
    def is_pass(self) -> bool:
        """Whether every claim checked held."""
        return self is Verdict.PASS


_MESSAGES = {
    "PASS": "every claim checked held",
    "FAIL": "a claim was violated",
    "ERROR": "a controller or its factory crashed, or returned something invalid",
    "INCONCLUSIVE": "too little could be checked to judge",
    "UNKNOWN": "no results to judge",
}
