"""String options checked at the Python boundary: each option is an Enum of its values, and
:func:`choice` turns a user's value into its member or raises a ValueError that lists the
accepted values (the same message for every option)."""

from __future__ import annotations

import enum
from typing import Type, TypeVar

__all__ = ["choice"]

E = TypeVar("E", bound=enum.Enum)


def choice(kind: Type[E], value: object, name: str) -> E:
    """The member of ``kind`` whose value is ``value`` (or ``value`` itself when it is one);
    ValueError "``name`` must be one of 'a', 'b', got 'c'" otherwise."""
    if isinstance(value, kind):
        return value
    for member in kind:
        try:
            same = bool(value == member.value)
        except (TypeError, ValueError):  # an array, or a type that refuses the comparison
            same = False
        if same:
            return member
    accepted = ", ".join(repr(m.value) for m in kind)
    raise ValueError(f"{name} must be one of {accepted}, got {value!r}")
