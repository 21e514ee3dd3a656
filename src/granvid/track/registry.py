"""Every tracker by name, behind one interface: ``make_tracker(name, preset, params, init)``.

The CLI (``track``, ``compare``, ``analyze``), ``granvid bench`` and the benchmarks build their
trackers here, so a method, its presets and its ``--param`` fields are named once.

Whatever the method, the object returned has ``update(frame) -> list[Track]``:

* unsupervised: ``nrft`` (book ch. 4), the rule bases ``prb``, ``ngrrb``, ``ru``, ``nrbfg``
  (book ch. 3, :mod:`granvid.track.nrbfg`), ``grdl`` (book ch. 6, GrDLODT,
  :mod:`granvid.track.grdl`), ``mog2-norfair``, ``granular-norfair``, ``hog-norfair``
  (:mod:`granvid.track.baselines`);
* from a first box (``init`` required): ``re-sptmp`` (book ch. 2), OpenCV's ``csrt`` and
  ``kcf``; the box starts the tracker on the first frame given (:class:`FromBox`).

Presets: ``book`` (the method's config dataclass as it stands: the book's method with the
documented decisions), ``granular`` (nrft: the granular object evidence for real video,
:meth:`NRFTConfig.granular`), ``crowd`` (nrft: :meth:`NRFTConfig.crowd`), ``literal``
(re-sptmp: :meth:`RESpTmpConfig.literal`). Without a preset each method takes its default one
(:data:`DEFAULT_PRESETS`): ``granular`` for nrft (**[decision]**, since 2026-12-18: ahead of
``book`` on every real dev sequence and after H.264, ``docs/results/ch4.md``), ``book`` for
the others. ``params`` are fields of the method's
config dataclass (nrft, re-sptmp, the rule bases, grdl) or keyword arguments of its
constructor (the baselines), each named and typed by :func:`param_defaults`.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from typing import Any

from granvid.errors import ParameterError, check_choice
from granvid.types import Box, Frame, Track

__all__ = [
    "METHODS",
    "FROM_BOX",
    "UNSUPERVISED",
    "RULE_BASES",
    "PRESETS",
    "DEFAULT_PRESETS",
    "default_preset",
    "FromBox",
    "make_tracker",
    "param_defaults",
    "needs_box",
    "BACKFILLED",
    "backfills",
]

#: the rule-base trackers of book ch. 3 (:mod:`granvid.track.nrbfg`)
RULE_BASES = ("prb", "ngrrb", "ru", "nrbfg")
UNSUPERVISED = ("nrft", *RULE_BASES, "grdl", "mog2-norfair", "granular-norfair", "hog-norfair")
FROM_BOX = ("re-sptmp", "csrt", "kcf")
METHODS = UNSUPERVISED + FROM_BOX
#: the presets each method has (``book``: its config as it stands)
PRESETS: dict[str, tuple[str, ...]] = {
    "nrft": ("book", "granular", "crowd"),
    "re-sptmp": ("book", "literal"),
}
#: the preset a method takes when none is named (module docstring); ``book`` elsewhere
DEFAULT_PRESETS: dict[str, str] = {"nrft": "granular"}


def default_preset(name: str) -> str:
    """The preset ``name`` takes when none is given."""
    check_choice("method", name, METHODS)
    return DEFAULT_PRESETS.get(name, "book")


#: the methods whose track file holds a confirmed track from the first frame it was seen
#: (:func:`granvid.outputs.tracks.tentative_boxes`) unless ``--no-backfill``; the others'
#: from its confirmation unless ``--backfill``. **[decision]** (2026-12-25), measured on every
#: real dev sequence and the synthetic scenes (``docs/results/ch4.md``, "Ninth round"): NRFT
#: gains on all of them (its confirmation is slow and its tentative path is what it confirms);
#: the Norfair baselines and GrDLODT, which confirm after 3 matches, lose on TUD-Campus and
#: on the synthetic scenes' mean (their tentative boxes are often a false blob's).
BACKFILLED = frozenset({"nrft"})


def backfills(name: str, asked: bool | None = None) -> bool:
    """Whether the track file of method ``name`` is backfilled: ``asked`` (``--backfill`` /
    ``--no-backfill``) when given, else :data:`BACKFILLED`'s default."""
    check_choice("method", name, METHODS)
    return name in BACKFILLED if asked is None else bool(asked)


def needs_box(name: str) -> bool:
    """The method starts from a box on the first frame."""
    check_choice("method", name, METHODS)
    return name in FROM_BOX


def _target(name: str) -> Any:
    """The class a method's parameters belong to (a config dataclass or a constructor)."""
    from granvid.track import baselines as B

    if name == "nrft":
        from granvid.track.nrft import NRFTConfig

        return NRFTConfig
    if name == "re-sptmp":
        from granvid.track.re_sptmp import RESpTmpConfig

        return RESpTmpConfig
    if name in RULE_BASES:
        from granvid.track.nrbfg import RuleBaseConfig

        return RuleBaseConfig
    if name == "grdl":
        from granvid.track.grdl import GrDLConfig

        return GrDLConfig
    return {
        "mog2-norfair": B.MOG2NorfairTracker,
        "granular-norfair": B.GranularNorfairTracker,
        "hog-norfair": B.HOGNorfairTracker,
        "csrt": B.OpenCVSingleTracker,
        "kcf": B.OpenCVSingleTracker,
    }[name]


def param_defaults(name: str) -> dict[str, Any]:
    """The parameters ``make_tracker(name, params=...)`` accepts, with their defaults."""
    check_choice("method", name, METHODS)
    target = _target(name)
    if dataclasses.is_dataclass(target):
        # a rule base's variant is its method's name, not a parameter
        return {f.name: f.default for f in dataclasses.fields(target) if f.name != "variant"}
    out: dict[str, Any] = {}
    for cls in target.__mro__:  # the constructor's keywords, its bases' included
        init = cls.__dict__.get("__init__")
        if init is None:
            continue
        for p in inspect.signature(init).parameters.values():
            if p.kind == p.KEYWORD_ONLY and p.default is not p.empty:
                out.setdefault(p.name, p.default)
    out.pop("kind", None)  # csrt / kcf are two methods, not a parameter
    return out


class FromBox:
    """A tracker started from a box (``init(frame, box)`` / ``update(frame) -> Track``) seen
    through the multi-object interface: the first ``update`` starts it on ``init``."""

    def __init__(self, tracker: Any, init: Box) -> None:
        self.tracker, self.init_box = tracker, init
        self._started = False

    @property
    def config(self) -> Any:
        inner = getattr(self.tracker, "tracker", self.tracker)  # SelfCorrecting wraps one
        return getattr(inner, "config", None)

    def update(self, frame: Frame) -> list[Track]:
        if not self._started:
            self._started = True
            return [self.tracker.init(frame, self.init_box)]
        return [self.tracker.update(frame)]


def make_tracker(
    name: str,
    preset: str | None = None,
    params: Mapping[str, Any] | None = None,
    init: Box | None = None,
    *,
    self_correct: float | None = None,
    self_correct_index: str = "b",
) -> Any:
    """Build the tracker ``name`` (module docstring) with ``preset`` (``None``: the method's
    :func:`default_preset`). ``init`` is required by (and only taken by) the from-box methods;
    ``self_correct`` (re-sptmp) re-tracks the frames whose b-index exceeds it (book Fig. 5.3),
    or with ``self_correct_index="s"`` whose support index is below it
    (:class:`~granvid.track.SelfCorrecting`)."""
    check_choice("method", name, METHODS)
    presets = PRESETS.get(name, ("book",))
    preset = default_preset(name) if preset is None else preset
    if preset not in presets:
        raise ParameterError(
            f"--preset {preset} does not apply to {name} (its presets: {', '.join(presets)})"
        )
    params = dict(params or {})
    unknown = set(params) - set(param_defaults(name))
    if unknown:
        raise ParameterError(
            f"{name} has no parameter {', '.join(sorted(unknown))}; "
            f"known: {', '.join(sorted(param_defaults(name)))}"
        )
    if needs_box(name) != (init is not None):
        raise ParameterError(
            f"{name} starts from a box: give --init-box or --init-gt"
            if init is None
            else f"{name} is unsupervised: it takes no --init-box/--init-gt"
        )
    if self_correct is not None and name != "re-sptmp":
        raise ParameterError("--self-correct applies to --method re-sptmp only")
    target = _target(name)
    if name == "nrft":
        from granvid.track.nrft import NRFTTracker

        build = {"crowd": target.crowd, "granular": target.granular}.get(preset, target)
        return NRFTTracker(build(**params))
    if name == "re-sptmp":
        from granvid.track import RESpTmpTracker, SelfCorrecting

        tracker: Any = RESpTmpTracker(
            target.literal(**params) if preset == "literal" else target(**params)
        )
        if self_correct is not None:
            tracker = (
                SelfCorrecting(tracker, b_max=self_correct)
                if self_correct_index == "b"
                else SelfCorrecting(tracker, index=self_correct_index, s_min=self_correct)
            )
        return FromBox(tracker, init)
    if name in RULE_BASES:
        from granvid.track.nrbfg import RuleBaseTracker

        return RuleBaseTracker(target(variant=name, **params))
    if name == "grdl":
        from granvid.track.grdl import GrDLTracker

        return GrDLTracker(target(**params))
    if name in ("csrt", "kcf"):
        return FromBox(target(name), init)
    return target(**params)
