"""NRBFG and its rule bases: unsupervised tracking by rough rule bases adapted with granular flow
graphs (book ch. 3, SPEC §3).

**Status: experimental** (``granvid track --method prb|ngrrb|ru|nrbfg``); every measured number
is in ``docs/results/ch3.md``. The package: :mod:`~granvid.track.nrbfg.config` (every
parameter), :mod:`~.rulebase` (rule bases over coded attributes, measured with
:mod:`granvid.rough`), :mod:`~.tracker` (the per-frame algorithm).

Per frame ``t`` (``th`` binarizes every difference of gray levels, **[decision]**: the book
prints no value; ``diff="rgb"`` takes the largest channel difference instead, the book's
"difference in RGB-D feature space" — it finds red on green grass, 11 gray levels apart, and
fires on JPEG colour noise, measured in ``docs/results/ch3.md``):

1. **Initial unsupervised labelling** (Eq. 3.6-3.7, SPEC §3.1), as soon as ``P`` previous
   frames are held: ``τ_p = |f_t − f_{t−p}| > th``, ``low(O) = ∩_p τ_p``, ``upp(O) = low(O) ∪
   τ_P``; the objects are the connected regions of ``upp(O)`` (≥ ``min_area``) holding
   ``low(O)`` pixels. While nothing moves the tracker waits (a note in :attr:`log`). The
   spatio-temporal model region is the changed pixels against some of the last ``P`` frames,
   or (``sptmp="granules"``) the moving 3-D spatio-temporal granules of Eq. 3.2-3.4. The
   object model: the colour granules (Eq. 3.5, :func:`granvid.granules.color_granules`,
   ``thr_c``) of the objects' ``low(O)`` RGB values and of their depth values
   (:class:`~.tracker.ColourModel`).
2. **PRB** (SPEC §3.2, Table 3.1): per pixel ``T_RGB`` (``τ_1``), ``T_D`` (the depth change),
   ``RGB_V`` / ``D_V`` (the colour / depth value lies in a granule of the model: ``W``, else
   ``Ou``),
   ``Sp_L`` (inside the probable location: the difference regions' boxes and last frame's
   objects' boxes scaled by ``spread`` = 1.5). RGB-only video drops ``T_D`` and ``D_V``. The
   rule base is learnt from the labelled frame's pixels (decision ``O`` on its objects); a
   class it never saw is decided by the book's reduced rules (``prb_rules="reduced"`` uses
   them alone). :meth:`RuleBase.reducts` / :meth:`RuleBase.core` give the table's structure
   through :mod:`granvid.rough`.
3. **NGrRB** (SPEC §3.3, Table 3.2): per spatio-color granule of the frame (Eq. 3.1, ``thr``)
   ``ℵsp-tmp``, ``ℵRGB`` (and ``ℵD``) ∈ {``NB``, ``PB``, ``Be``, ``CC``} against the model's
   regions (:func:`~.rulebase.granule_relations`); the rules with their certainty and coverage
   are learnt from the labelled frame's granules (object when ≥ ``label_share`` of it is);
   a granule whose class no labelled granule fell in is *uncovered* (background), and the
   frame's **coverage** (:attr:`log`) is the covered share of its granules.
4. **RU** relearns the models and the rules on every frame; **NRBFG** (SPEC §3.4) builds the
   training flow graph (input O / B → each attribute's value → decision correct / wrong,
   ``φ`` = granules) when it learns, a test flow graph per frame, the expected graph for the
   frame's input ratio and the mutual dependency ``μ``; Algorithm 1 updates only the
   attributes whose branches deviate (a new object, a stop, a colour change), through
   :class:`granvid.rough.FlowGraph`: their models, then the rules and the training graph
   from the last ``P`` frames (``update="ranges"``: the models alone). The evidence for a
   frame is its own unsupervised labelling joined with the objects found (**[decision]**), and
   a relearning uses the last ``P`` frames (:meth:`RuleBaseTracker._relearn`).
5. **Objects → tracks**: the decided object map, opened and closed, its regions of at least
   ``min_area`` px continue the track whose last box they overlap most (Hungarian on IoU);
   each track's lower approximation holds its pixels decided by certain rules, the upper all.
"""

from granvid.track.nrbfg.config import VARIANTS, RuleBaseConfig
from granvid.track.nrbfg.rulebase import RuleBase, granule_relations
from granvid.track.nrbfg.tracker import RuleBaseTracker, differences, label_objects

__all__ = [
    "RuleBaseConfig",
    "RuleBaseTracker",
    "RuleBase",
    "VARIANTS",
    "granule_relations",
    "label_objects",
    "differences",
]
