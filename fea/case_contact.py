"""The case file's ``[[contact]]`` tables: frictionless self-contact (``fea.contact``).

::

    [[contact]]                 # the closing cavity folds of a bent FAE
    boundary = "cavity_*"       # a boundary, a pattern of them, or "exterior" (the facets
                                # in no named group)
    search_gap_mm = 2.0         # pairs across reference gaps up to this (mm)
    # penalty_n_per_mm3 = 2.5   # default 100 mu / search_gap_mm (mu = 2 C10, the softest)
    # softening_mm = 0.02       # the pressure starts at this clearance (default 0: hard)

Errors name the key, e.g. ``contact[0].search_gap_mm = 0 is not allowed: must be > 0``.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from fea.contact import Contact

#: the ``boundary`` value that means every boundary facet in no named group
EXTERIOR = "exterior"


class ContactSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    boundary: Annotated[str, Field(min_length=1)]
    search_gap_mm: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] = 2.0
    penalty_n_per_mm3: Annotated[float | None, Field(gt=0, allow_inf_nan=False)] = None
    softening_mm: Annotated[float, Field(ge=0, le=100, allow_inf_nan=False)] = 0.0

    def to_core(self) -> Contact:
        return Contact(None if self.boundary == EXTERIOR else self.boundary,
                       self.search_gap_mm, self.penalty_n_per_mm3, self.softening_mm)
