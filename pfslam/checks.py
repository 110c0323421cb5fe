"""Checks that configuration dataclasses run on their own fields in ``__post_init__``.

Each takes the dataclass and the names of the fields to check, and raises ``ValueError`` naming the
class, the field and the value, e.g. ``SensorModelConfig.sigma_m must be positive and finite, got 0.0``.

>>> from dataclasses import dataclass
>>> @dataclass
... class C:
...     sigma_m: float = 0.0
>>> positive(C(), "sigma_m")
Traceback (most recent call last):
...
ValueError: C.sigma_m must be positive and finite, got 0.0
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any


def _number(v: object) -> bool:
    return isinstance(v, Real) and math.isfinite(v)


def positive(owner: object, *names: str) -> None:
    """Each field is a finite number above 0."""
    for name in names:
        v = getattr(owner, name)
        if not (_number(v) and v > 0):
            raise ValueError(f"{type(owner).__name__}.{name} must be positive and finite, got {v!r}")


def non_negative(owner: object, *names: str) -> None:
    """Each field is a finite number at or above 0."""
    for name in names:
        v = getattr(owner, name)
        if not (_number(v) and v >= 0):
            raise ValueError(f"{type(owner).__name__}.{name} must be non-negative and finite, got {v!r}")


def optional_positive(owner: object, *names: str) -> None:
    """Each field is ``None`` or a finite number above 0."""
    for name in names:
        if getattr(owner, name) is not None:
            positive(owner, name)


def one_of(owner: object, name: str, choices: Any) -> None:
    """The field is one of ``choices``."""
    v = getattr(owner, name)
    if v not in choices:
        raise ValueError(f"{type(owner).__name__}.{name} must be one of {sorted(choices)}, got {v!r}")


def at_least_one(owner: object, *names: str) -> None:
    """Each field is an integer (not a bool) of at least 1."""
    for name in names:
        v = getattr(owner, name)
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise ValueError(f"{type(owner).__name__}.{name} must be an integer of at least 1, got {v!r}")
