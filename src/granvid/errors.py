"""Typed errors.

Every error a user can cause (a missing file, a corrupt video, a malformed ground-truth line, an
impossible parameter) is raised as a subclass of :class:`GranvidError` whose message names the
file or parameter and what was expected, in one line. The CLI turns them into one line on stderr
and exit code 2 (:class:`ParameterError`, a usage mistake) or 1 (everything else).
"""

from __future__ import annotations

__all__ = ["GranvidError", "SourceError", "FormatError", "ParameterError", "DependencyError"]


class GranvidError(Exception):
    """Base class of every error granvid raises on purpose."""

    exit_code = 1


class SourceError(GranvidError):
    """A video, camera, stream or frame folder cannot be opened or read."""


class FormatError(GranvidError, ValueError):
    """A file is readable but its content is not in the expected format (names the line)."""


class ParameterError(GranvidError, ValueError):
    """A parameter has an impossible value (names the parameter and the allowed range)."""

    exit_code = 2


class DependencyError(GranvidError):
    """An optional part is used without its extra installed (names the extra to install)."""


def check_choice(name: str, value: object, choices: tuple) -> None:
    """Raise :class:`ParameterError` unless ``value`` is one of ``choices``."""
    if value not in choices:
        allowed = " or ".join(repr(c) for c in choices)
        raise ParameterError(f"{name} must be {allowed}, got {value!r}")


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    """Raise :class:`ParameterError` unless ``value`` is > 0 (or >= 0 with ``allow_zero``)."""
    ok = value >= 0 if allow_zero else value > 0
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} must be {bound}, got {value!r}")
