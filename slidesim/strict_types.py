"""Strict field types for the files users write (case files, sweep specs).

pydantic's default ("lax") mode reads ``true`` as 1, ``"0.3"`` as 0.3 and accepts ``.inf`` and
``.nan``; in a case file each of those is a mistake to report, not a value to use.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Strict
from pydantic.types import AllowInfNan

Number = Annotated[float, Strict(), AllowInfNan(False)]
"""A finite real number: an integer or a decimal in the file; not true/false, not a quoted
string, not .inf or .nan."""

Integer = Annotated[int, Strict()]
"""An integer written as one (not 1.0, not true)."""

Flag = Annotated[bool, Strict()]
"""true or false (not 1, "yes" or "on")."""
