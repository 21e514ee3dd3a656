"""The rule-base trackers' parameters (book ch. 3, SPEC §3) and the documented decisions."""

from __future__ import annotations

from dataclasses import dataclass

from granvid.errors import ParameterError, check_choice

__all__ = ["RuleBaseConfig", "VARIANTS"]

#: the four methods of the chapter (Tables 3.3-3.4)
VARIANTS = ("prb", "ngrrb", "ru", "nrbfg")


@dataclass(frozen=True)
class RuleBaseConfig:
    """Every parameter of :class:`~granvid.track.nrbfg.RuleBaseTracker`; the steps are those of
    the package docstring (:mod:`granvid.track.nrbfg`). Pixel values are at the processing size.

    Attributes
    ----------
    variant : {"prb", "ngrrb", "ru", "nrbfg"}, default "nrbfg"
        Pixel rule base (§3.2), granular rule base (§3.3, learnt once), the granular rule base
        relearnt every frame (RU) or adapted by the granular flow graph (NRBFG, §3.4).
    P : int, default 6
        Frames of the initial labelling (Eq. 3.6-3.7) and of every model update; the book's.
    th : float, default 20
        **[decision]** a pixel changes (``τ_p``, ``T_RGB``) when it differs by more than this;
        the book does not print its binarization threshold.
    diff : {"gray", "rgb"}, default "gray"
        **[switch]** the difference of gray levels (the book's weights, as
        :func:`granvid.granules.temporal_differences`) or the largest channel difference.
    th_depth : float, default 10
        The same for depth (``T_D``), depth levels.
    thr : float, default 30
        ``Thr`` of the spatio-color granules the granular rule base classifies (Eq. 3.1).
    thr_c : float, default 8
        ``Thr_c`` of the colour granules (Eq. 3.5, :func:`granvid.granules.color_granules`) of
        the RGB model (``RGB_V`` / ``ℵRGB``) and of the depth model, per channel.
        **[decision]** 8 rather than the book's 5. Measured for NGrRB: CDnet highway MOTA / IDF1
        0.45 / 0.68 at 8 and −0.51 / 0.17 at 5 (JPEG colour noise leaves the narrower
        granules); mean MOTA on `single`, `appear`, `occlusion` and `stop-go`, seeds 1 and 3,
        0.08 at 8 and 0.35 at 5. Real footage decided it.
    sptmp : {"changed", "granules"}, default "changed"
        **[switch]** the spatio-temporal model region that ``ℵsp-tmp`` relates a granule to.
        ``"changed"`` (**[decision]**): the pixels changed (``τ_p``) against some of the last
        ``P`` frames, the current frame's projection of the changed volume of Eq. 3.4.
        ``"granules"``: the 3-D spatio-temporal granules of Eq. 3.2-3.4
        (:class:`granvid.granules.SpatioTemporal` over the ``P × H × W`` volume of gray-level
        differences, adaptive ``Thr_t``); the region is the pixels of the moving granules
        (mean ``τ`` ≥ ``Thr_t``) in any of the ``P`` planes. Both are taken inside ``Sp_L``.
    spread : float, default 1.5
        The probable location ``Sp_L``: the boxes of the difference regions between successive
        frames, scaled by this about their centres (the book's "1.5 times").
    join : int, default 9
        **[decision]** changed pixels within this many px are one difference region.
    be, nb : float, default 0.9, 0.1
        ``Be`` when at least ``be`` of a granule's pixels lie in the model's region, ``NB`` below
        ``nb``, ``PB`` between (SPEC §3.3).
    label_share : float, default 0.5
        A granule of a labelled frame is an object granule when at least this share of its
        pixels is in ``upp(O)``.
    prb_rules : {"learnt", "reduced"}, default "learnt"
        PRB decides each pixel by the rules learnt from the labelled frame (the book's reduced
        rules for the classes it never saw), or by the book's two reduced rules only.
    delta : float, default 0.1
        Algorithm 1: a branch deviates when ``|μ − 1| > delta``.
    tol : float, default 0.05
        Algorithm 1: no update while ``μ`` of both decision nodes is within ``tol`` of 1
        (**[decision]**: the book's "μ = 1" on real counts is never exact).
    update : {"rules", "ranges"}, default "rules"
        **[switch]** what NRBFG's update (Algorithm 1) relearns. ``"rules"``: the deviating
        attributes' models (ranges) from the previous ``P`` frames, then the rule base and the
        training flow graph from those frames' granules, coded with the new models (RU's
        relearning, done only when the flow graph asks). ``"ranges"``: the book's words read
        literally ("update only those attributes' ranges from the previous P frames"): the
        models alone; the rules and the training flow graph learnt from the first frames stay.
    min_share : float, default 0.01
        **[decision]** Algorithm 1 leaves out the nodes and branches that carry less than this
        share of the flow in both graphs.
    min_area : int, default 40
        Smallest object region, px.
    match_iou : float, default 0.1
        IoU between a track's last box and a region for the region to continue it.
    min_hits : int, default 3
        **[decision]** a track is given out once its regions were found in this many frames
        (a region of one frame is a fragment more often than an object).
    max_missing : int, default 5
        Frames a track is kept without a region before it ends.
    """

    variant: str = "nrbfg"
    P: int = 6
    th: float = 20.0
    diff: str = "gray"
    th_depth: float = 10.0
    thr: float = 30.0
    thr_c: float = 8.0
    sptmp: str = "changed"
    spread: float = 1.5
    join: int = 9
    be: float = 0.9
    nb: float = 0.1
    label_share: float = 0.5
    prb_rules: str = "learnt"
    delta: float = 0.1
    tol: float = 0.05
    update: str = "rules"
    min_share: float = 0.01
    min_area: int = 40
    match_iou: float = 0.1
    min_hits: int = 3
    max_missing: int = 5

    def __post_init__(self) -> None:
        check_choice("variant", self.variant, VARIANTS)
        check_choice("prb_rules", self.prb_rules, ("learnt", "reduced"))
        check_choice("diff", self.diff, ("gray", "rgb"))
        check_choice("update", self.update, ("rules", "ranges"))
        check_choice("sptmp", self.sptmp, ("changed", "granules"))
        if self.P < 1:
            raise ParameterError(f"P must be >= 1, got {self.P}")
        if not self.th > 0 or not self.th_depth > 0 or not self.thr > 0 or not self.thr_c >= 1:
            raise ParameterError("need th > 0, th_depth > 0, thr > 0 and thr_c >= 1")
        if not self.spread >= 1:
            raise ParameterError(f"spread must be >= 1, got {self.spread}")
        if not 0 <= self.nb < self.be <= 1:
            raise ParameterError(f"need 0 <= nb < be <= 1, got nb={self.nb}, be={self.be}")
        if not 0 <= self.min_share < 1:
            raise ParameterError(f"min_share must be in [0, 1), got {self.min_share}")
        if not 0 < self.label_share <= 1 or not self.delta > 0 or not self.tol >= 0:
            raise ParameterError("need 0 < label_share <= 1, delta > 0 and tol >= 0")
        if self.join < 0:
            raise ParameterError(f"join must be >= 0, got {self.join}")
        if self.min_hits < 1:
            raise ParameterError(f"min_hits must be >= 1, got {self.min_hits}")
        if self.min_area < 1 or self.max_missing < 0 or not 0 <= self.match_iou <= 1:
            raise ParameterError("need min_area >= 1, max_missing >= 0, 0 <= match_iou <= 1")
