"""One finding of a design or fabrication check, as data (docs/architecture.md).

A :class:`Check` is ``id``, ``level`` (``error`` | ``warning`` | ``info``), a one-line
``message``, the measured ``value`` and the ``limit`` it is compared with (both in the unit named
by ``unit``), and the ``subject`` (``"proximal.outer"``, ``"distal"`` …).  It sits at the bottom
of the layers so that the checks on the parameters (:mod:`catr_fab.validation.design_checks`)
and those measured on the cut geometry (:mod:`catr_fab.fabrication.checks`) report in one type
without either importing the other.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["Check", "LEVELS"]

#: The levels of a check, most severe first.
LEVELS = ("error", "warning", "info")


@dataclass(frozen=True, slots=True)
class Check:
    id: str
    level: str
    message: str
    subject: str
    value: float | None = None
    limit: float | None = None
    unit: str = ""

    def as_dict(self) -> dict:
        return asdict(self)
