"""Rough sets over a frame (Eq. 7.5), motion entropy (Eqs. 7.6–7.9) and Algorithm 6's decision
(book §7.3.2–7.4, SPEC §7.2). Pure functions over the displacement vectors of one object.

Displacements ``d`` are the ``(P − 1) × 2`` signed integer vectors of Eq. 7.4, most recent
first. ``|d|`` is the Manhattan norm; two vectors' signs *agree* when both components agree, a
zero component agreeing with anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granvid.errors import ParameterError, check_choice

__all__ = [
    "CONT_MOV",
    "RND_MOV",
    "SUDD_CHNG",
    "RoughMembership",
    "membership",
    "continuous_but_one",
    "signs_agree",
    "motion_entropy",
    "decide",
    "reversal",
    "static_transition",
    "change_offset",
]

CONT_MOV, RND_MOV, SUDD_CHNG = "ContMov", "RndMov", "SuddChng"


def signs_agree(a, b) -> bool:
    """Both components agree in sign (a zero component agrees with anything)."""
    return not (a[0] * b[0] < 0 or a[1] * b[1] < 0)


def _rows(d) -> list[tuple[float, float]]:
    """Displacements as a list of ``(dy, dx)`` (the functions below are per-object and tiny:
    plain Python beats numpy's per-call cost here)."""
    a = np.asarray(d).reshape(-1, 2)
    return [(float(y), float(x)) for y, x in a.tolist()]


def _moving(v: tuple[float, float]) -> bool:
    return v[0] != 0 or v[1] != 0


def _no_two_opposed(rows: list[tuple[float, float]]) -> bool:
    """Every pair of the vectors agrees in sign (:func:`signs_agree`): per component, none is
    positive where another is negative."""
    return not any(any(v[k] > 0 for v in rows) and any(v[k] < 0 for v in rows) for k in (0, 1))


@dataclass(frozen=True)
class RoughMembership:
    """Where an object's motion granule lies among the four rough sets of Eq. 7.5."""

    lower_object: bool  # |d_p| > 0 for all p, all signs agree (continuous mover)
    upper_object: bool  # |d_p| > 0 for some p, at least two d_p share a sign
    lower_background: bool  # |d_p| = 0 for all p (static)
    upper_background: bool  # |d_p| = 0 for some p

    @property
    def object_boundary(self) -> bool:
        return self.upper_object and not self.lower_object

    @property
    def background_boundary(self) -> bool:
        return self.upper_background and not self.lower_background


def membership(d: np.ndarray) -> RoughMembership:
    """The four memberships of Eq. 7.5 from the displacements ``d`` (``n × 2``).

    **[decision]** "every ``d_p`` has the same sign" is read as every moving ``d_p`` agreeing
    with the most recent moving one (zero components agree with anything, so ``(2, 0)``,
    ``(2, 3)``, ``(2, −3)`` is in ``low(O_t)``). Every pair agreeing — the stricter reading,
    which :func:`continuous_but_one` uses — was measured on 2026-12-18 (seventh session) for
    this function and :func:`static_transition`: with motion granules CDnet highway's false
    sudden changes 5.6 → 2.2 per 1000 frames but `sudden-change` 13/16 → 12/16 found (seeds
    0–7); with tracks no event changed and the highway's vehicles ``ContMov`` 83 → 82 %. Not
    adopted: it loses a labelled change the goal keeps.
    """
    r = _rows(d)
    if not r:
        raise ParameterError("at least one displacement is needed")
    nz = [v for v in r if _moving(v)]
    agree_all = bool(nz) and all(signs_agree(nz[0], v) for v in nz[1:])
    share = any(signs_agree(nz[i], nz[j]) for i in range(len(nz)) for j in range(i + 1, len(nz)))
    return RoughMembership(
        lower_object=len(nz) == len(r) and agree_all,
        upper_object=bool(nz) and share,
        lower_background=not nz,
        upper_background=len(nz) < len(r),
    )


def continuous_but_one(d: np.ndarray) -> bool:
    """The object lies in ``low(O_t)`` (Eq. 7.5) once at most one of the window's ``P + 1``
    positions is left out — **[decision, beyond Eq. 7.5]**, for tracked objects
    (``ConceptConfig.outlier_boxes``).

    A tracker's box is a measurement: for one frame it may take in a neighbour or lose a part,
    which moves its centre without the object moving. One such box spoils *two* consecutive
    displacements (``d_j`` too far one way, ``d_{j+1}`` back), so a car driving steadily with
    one box off leaves ``low(O_t)`` for ``P`` frames. Leaving the newest or the oldest position
    out drops ``d_0`` or ``d_{P−1}``; leaving an inner one out joins its two displacements into
    one (``d_{j−1} + d_j``, the shift across it). A stop (two or more zero shifts) or a reversal
    stays out: no single position explains it.

    >>> continuous_but_one([[2, 0], [2, 0], [-5, 0], [7, 0], [2, 0], [2, 0]])  # one box off
    True
    >>> continuous_but_one([[0, 0], [0, 0], [2, 0], [2, 0], [2, 0], [2, 0]])  # a stop
    False
    """
    r = _rows(d)
    if len(r) < 3:  # nothing to leave out of a window of two shifts or fewer
        return membership(r).lower_object if r else False

    def low(rows: list[tuple[float, float]]) -> bool:
        return all(_moving(v) for v in rows) and _no_two_opposed(rows)

    if low(r) or low(r[1:]) or low(r[:-1]):
        return True
    return any(
        low([*r[: j - 1], (r[j - 1][0] + r[j][0], r[j - 1][1] + r[j][1]), *r[j + 1 :]])
        for j in range(1, len(r))
    )


def _large_share(v: list, mode: str, rel_tol: float) -> float:
    """``|V_L| / |V|`` with ``V_L = {v ≥ mean(v)}``: Manhattan magnitudes (``"magnitude"``) or
    per axis on the signed values, averaged (``"per-axis"``). With ``rel_tol`` a magnitude
    counts as large from ``(1 − rel_tol)·mean`` on."""
    if not v:
        return 1.0
    if mode == "magnitude":
        m = [abs(a) + abs(b) for a, b in v]
        lim = (1.0 - rel_tol) * sum(m) / len(m) - 1e-12
        return sum(x >= lim for x in m) / len(m)
    out = 0.0
    for k in range(2):
        c = [p[k] for p in v]
        lim = sum(c) / len(c) - 1e-12
        out += sum(x >= lim for x in c) / len(c)
    return out / 2


def motion_entropy(
    d: np.ndarray, *, mode: str = "magnitude", rel_tol: float = 0.5, sc_deadzone: float = 1.0
) -> tuple[float, dict[str, float]]:
    """Motion entropy ``ME = MR·e^(1−MR)`` of an object (Eqs. 7.6–7.9).

    ``Shift`` = the displacements ``d`` (most recent first), ``SC_p = Shift_p − Shift_{p−1}``;
    ``VR = 1 − |Shift_L|/|Shift|``, ``AR = 1 − |SC_L|/|SC|``, ``MR = (VR + AR)/2``, where
    ``X_L = {x ∈ X : x ≥ mean(X)}`` — **[decision]** compared as Manhattan magnitudes
    (``mode="magnitude"``, default) or per axis on signed values, averaged (``"per-axis"``).
    Constant velocity gives ME = 0; ME is increasing in MR on [0, 1]. Returns ME and the parts.

    **[decision]** The literal test ``x ≥ mean`` is scale-free: one pixel of measurement noise
    in five equal shifts (2, 2, 2, 2, 1) already gives VR = 0.2, and one non-zero SC among
    zeros gives AR = 0.75 — a steady walker would read ME ≈ 0.8. Two tolerances, both at the
    one-pixel quantum of Eq. 7.4, keep the measure about motion: a shift is *large* from half
    the mean magnitude on (``rel_tol = 0.5``), and SC components of at most ``sc_deadzone``
    pixels are rounding, not acceleration. ``rel_tol=0, sc_deadzone=0`` is the literal book.
    """
    if mode not in ("magnitude", "per-axis"):
        raise ParameterError(f"mode must be 'magnitude' or 'per-axis', got {mode!r}")
    if not 0 <= rel_tol < 1 or sc_deadzone < 0:
        raise ParameterError("need 0 <= rel_tol < 1 and sc_deadzone >= 0")
    shift = _rows(d)
    if len(shift) < 2:
        raise ParameterError("motion entropy needs at least two displacements (P >= 3)")
    sc = [
        tuple(0.0 if abs(a[k] - b[k]) <= sc_deadzone else a[k] - b[k] for k in range(2))
        for a, b in zip(shift[:-1], shift[1:])
    ]
    vr = 1.0 - _large_share(shift, mode, rel_tol)
    ar = 1.0 - _large_share(sc, mode, 0.0)
    mr = 0.5 * (vr + ar)
    me = mr * math.exp(1.0 - mr)
    return me, {"VR": vr, "AR": ar, "MR": mr}


def reversal(d: np.ndarray, *, run: int = 2, axis: str = "median") -> bool:
    """A direction change inside the window: along the major axis of motion, the non-zero
    components form a recent and an older run of at least ``run`` each, of opposite signs
    (one sign change; the minor axis is ignored — a flickering part of a walker moves its
    extent up and down without any change of direction).

    ``axis``: how the major axis is chosen. **[decision]** ``"median"`` (default): the axis of
    the larger median |component| (ties: the larger sum) — one jump of a box that grew on one
    side (a car's box taking in its neighbour's shadow) must not make the car's lateral
    jitter its "major" axis and a sign flip there a turn; ``"sum"``: the larger mean |d|.

    >>> d = [[2, -1], [2, -2], [3, -7], [2, 1], [2, 1], [2, 2]]   # driving down, one box jump
    >>> reversal(d, run=3, axis="sum"), reversal(d, run=3)
    (True, False)
    """
    r = _rows(d)
    check_choice("axis", axis, ("median", "sum"))
    sy, sx = sum(abs(v[0]) for v in r), sum(abs(v[1]) for v in r)
    if axis == "median" and r:
        my = float(np.median([abs(v[0]) for v in r]))
        mx = float(np.median([abs(v[1]) for v in r]))
        ax = 0 if my > mx or (my == mx and sy > sx) else 1
    else:
        ax = 0 if sy > sx else 1
    sg = [1 if v[ax] > 0 else -1 for v in r if v[ax] != 0]
    flips = [i for i in range(1, len(sg)) if sg[i] != sg[i - 1]]
    return len(flips) == 1 and flips[0] >= run and len(sg) - flips[0] >= run


def static_transition(d: np.ndarray, *, run: int = 2, ratio: float = 2.0) -> str | None:
    """``"stop"`` (moving-to-static: recent zeros, older moving), ``"start"`` (static-to-moving)
    or None: the zero displacements form one run at one end of the window, the moving ones —
    at least ``run`` of them — the rest, agreeing in sign and steady (largest / smallest
    magnitude at most ``ratio``: a mover, not a flicker)."""
    r = _rows(d)
    moving = [_moving(v) for v in r]
    nz = [v for v, m in zip(r, moving) if m]
    if len(nz) < run or len(nz) == len(r):
        return None
    if sum(moving[i] != moving[i - 1] for i in range(1, len(r))) != 1:
        return None
    if not all(signs_agree(nz[0], v) for v in nz[1:]):
        return None
    mag = [abs(v[0]) + abs(v[1]) for v in nz]
    if max(mag) > ratio * min(mag):
        return None
    return "start" if moving[0] else "stop"


def change_offset(d: np.ndarray) -> int:
    """How many displacements back the motion pattern changed: the length of the recent run
    (of zeros, or of moving displacements agreeing with the most recent one) before the first
    displacement that breaks it; the whole length when nothing breaks it."""
    r = _rows(d)
    m0 = _moving(r[0]) if r else False
    for j in range(1, len(r)):
        if _moving(r[j]) != m0 or (m0 and not signs_agree(r[0], r[j])):
            return j
    return len(r)


def decide(
    m: RoughMembership, me: float, *, cont_max: float = 0.2, sudden_min: float = 0.9,
    strict: bool = True, consistent: bool = True, turned: bool = False, steady: bool = False,
) -> str:  # fmt: skip
    """Algorithm 6: ``ContMov`` if in ``low(O_t)`` or ``ME ≤ 0.2``; ``SuddChng`` if in
    ``upp(B_t) − low(B_t)`` and ``ME > 0.9``; ``RndMov`` (noise / newly appeared) otherwise.

    The book's third rule (``upp(O_t) − low(O_t)`` and ``0.2 < ME ≤ 0.9``) leaves two cases
    unassigned — ``ME > 0.9`` with no zero displacement, and a background-boundary object with
    ``ME ≤ 0.9`` outside the object boundary. **[decision]** both go to ``RndMov``, the "other"
    class of §7.3.2. ``strict=False`` decides by ME alone (ContMov ≤ 0.2 < RndMov ≤ 0.9 <
    SuddChng).

    ``consistent`` (from :func:`static_transition`): **[decision]** the book's sudden changes
    are "static-to-moving or moving-to-static"; a jittering mover also has zero shifts among
    large ones (ME > 0.9 in the background boundary), but scattered and with moving shifts that
    point every way. A ``SuddChng`` by ME needs the window to be one such transition; pass
    ``True`` to skip the test (Algorithm 6 alone).

    ``turned`` (from :func:`reversal`): **[decision, beyond Algorithm 6]** a reversal at
    constant speed keeps every shift's magnitude, so VR = 0 and ME ≤ 0.82 whatever the reading;
    an object-boundary object whose displacements form two opposite consistent runs is
    ``SuddChng`` too (the conceptualizer's ``reversals`` switch; off gives Algorithm 6 alone).

    ``steady`` (from :func:`continuous_but_one`): **[decision, beyond Algorithm 6]** an object
    that is not ``SuddChng`` and would be in ``low(O_t)`` but for one outlying position is
    ``ContMov`` (a tracked box off for one frame). It is tested after both ``SuddChng`` rules,
    so it moves objects from ``RndMov`` to ``ContMov`` only and never changes an event.
    """
    if m.lower_object:
        return CONT_MOV
    if me > sudden_min and consistent and (m.background_boundary or not strict):
        return SUDD_CHNG
    if turned and m.object_boundary:
        return SUDD_CHNG
    if me <= cont_max or steady:
        return CONT_MOV
    return RND_MOV
