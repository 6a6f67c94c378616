"""Package faces whose members are imported when first used, not when the package is.

Importing any submodule runs its package's ``__init__`` first, so a face that imported its
members eagerly would make ``import mocapfill_gui.engine.api`` pay for every fill method and
would close import circles through the package. A face instead names each export and the
module it lives in; Python's module ``__getattr__`` (PEP 562) imports that module on first
use. The face also imports them under ``TYPE_CHECKING``, so mypy and editors see the real
types; tests/test_architecture.py checks that every export resolves.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def exports(package: str, where: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``'s face: ``where`` maps each exported name
    to the module defining it. A name, once imported, is kept in the package like any global."""

    def __getattr__(name: str) -> Any:
        try:
            module = where[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(where) | set(vars(sys.modules[package])))

    return __getattr__, __dir__
