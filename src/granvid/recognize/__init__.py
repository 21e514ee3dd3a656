"""Granulated deep learning (book ch. 6, SPEC §6; measured in ``docs/results/ch6.md``).

* the granulated convolution (:class:`~granvid.recognize.granulated.GranulatedConv2d`,
  SPEC §6.2);
* labelled crops split by sequence (:mod:`~granvid.recognize.data`);
* the recognizer with a granulated first layer, its seeded training, weights files and the
  shipped weights (:mod:`~granvid.recognize.network`, ``granvid train``, ``make weights``);
* the Z-number scene description (:mod:`~granvid.recognize.znumber`, SPEC §6.3, rule bases
  as data; ``granvid describe``);
* each track's label and the clutter filter for tracks and events
  (:mod:`~granvid.recognize.clutter`, ``--drop-clutter``).

GrDLODT itself (SPEC §6.1) is a tracker: :mod:`granvid.track.grdl`, ``granvid track --method
grdl``.

PyTorch is the optional ``dl`` extra (``pip install torch==2.13.0`` first, then
``granvid[dl]``); everything outside this package works without it, and using this package
without it raises :class:`granvid.errors.DependencyError` naming the extra.
"""

from __future__ import annotations

from typing import Any

from granvid.errors import DependencyError
from granvid.recognize.znumber import Region, ZNumber, ZRules, describe_frame, window_scores

__all__ = [
    "GranulatedConv2d",
    "require_torch",
    "ZRules",
    "ZNumber",
    "Region",
    "describe_frame",
    "window_scores",
]


def require_torch() -> Any:
    """The ``torch`` module, or a one-line :class:`DependencyError` naming the extra."""
    try:
        import torch
    except ImportError:
        raise DependencyError(
            "granvid.recognize needs PyTorch: pip install torch==2.13.0, then granvid[dl]"
        ) from None
    return torch


def __getattr__(name: str) -> Any:  # the layer imports torch: only when it is asked for
    if name == "GranulatedConv2d":
        require_torch()
        from granvid.recognize.granulated import GranulatedConv2d

        return GranulatedConv2d
    raise AttributeError(name)
