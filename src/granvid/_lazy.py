"""Lazy package exports (PEP 562): a package names what it exports and the module each comes
from, and imports that module only when the name is first used. ``granvid --help`` and the
``granvid batch`` front end then start without compiling or loading the numba kernels, SciPy
or OpenCV that the verbs themselves need."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(
    package: str, names: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``names`` maps each exported name to the
    submodule (relative to ``package``) that defines it."""

    def __getattr__(name: str) -> Any:  # noqa: N807 - the module hook's own name
        try:
            sub = names[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        return getattr(importlib.import_module(f"{package}.{sub}"), name)

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(names)

    return __getattr__, __dir__
