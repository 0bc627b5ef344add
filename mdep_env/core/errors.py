"""The one-line input error of a scenario field, and the bounded ``repr`` every such message uses.

Every layer that refuses a user's value (optics designs, the scenario schema, the env and thermal
sections, the solver budget) raises :class:`ScenarioError` naming the field and what is allowed.
"""

from __future__ import annotations

import reprlib
from typing import Any

__all__ = ["ScenarioError", "short_repr"]


class ScenarioError(ValueError):
    """A scenario field is missing, of the wrong type, or out of range (the message is one line)."""


_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 4
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlong = 40


def short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)`` cut to at most ``limit`` characters, at a cost bounded whatever the value.

    Every error message that shows a user's value uses this: a plain ``repr`` of a
    shared-alias YAML structure or of a huge string would take unbounded time and memory.
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        text = f"<integer of {value.bit_length()} bits>"
    elif isinstance(value, float | int | bool | type(None)):
        text = repr(value)
    else:
        try:
            text = _REPR.repr(value)
        except Exception:  # noqa: BLE001 - a value whose repr fails is still named
            text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
