"""NRFT: neighborhood rough filter tracking (book ch. 4, SPEC §4) — unsupervised, through overlap
and total occlusion.

**Status: experimental** (``granvid track --method nrft``). Measured on the synthetic scenes
(150 frames, seed 1, amodal ground truth, IoU 0.5): MOTA / IDF1 = ``occlusion`` 0.91 / 0.95
(the walker is reported ``occluded`` while hidden and keeps its id, its corners within 3 px
of the truth, on seeds 1–4), ``overlap`` 0.95 / 0.97 (no switch), ``appear`` 0.87 / 0.93
(late objects labelled within ``P`` frames), ``stop-go`` 0.94 / 0.97, ``sudden-change``
0.92 / 0.96, ``random-motion`` 0.92 / 0.96 (no track on a jittering distractor, seeds 0–3),
``multi`` 0.38 / 0.57 (uniform cars are found in pieces) — MOTA above MOG2 + Norfair on every
scene; CDnet highway MODA 0.27 (baseline −0.01). TUD-Campus: no track confirmed — at Thr 30 the
object map's regions are groups of people and their trails, not persons (the book's labelling
assumptions, §4.5.1: only 23 % of its person-frames have nobody near, and the walker who is
alone longest shares ~half his granules with the background, so he is found in pieces);
:meth:`NRFTConfig.crowd` (chosen on TUD-Campus) reaches MOTA −0.03 / IDF1 0.28 there (baseline
−0.85 / 0.18) but fails two synthetic scenes and OTB Crossing (``docs/results/ch4.md``). A frame
costs 4–6 ms at 320×240 (≈ 2.8× MOG2 in ``granvid bench track``).

Per frame (Algorithm 3):

1. **Granules and temporal inputs.** Spatio-color granules of the current frame (Eq. 3.1,
   Thr = 30, non-overlapping **[decision]** for speed; ``overlap=True`` is a switch). A granule's
   value in a frame is its mean colour over its pixels there (static camera). ``δ_c`` = granules
   whose value changes by more than ``T1`` between consecutive frames ``t−c → t−c+1``;
   ``δ_p`` = granules whose value in ``f_t`` differs by more than ``T2`` from ``f_{t−p}``;
   ``δ_P = ∪_p δ_p`` (Eq. 4.1–4.2; L∞ over channels). **[decision]** ``δ_P`` also holds the
   granules whose value differs by more than ``T2`` from the long-horizon three-point
   background (:class:`~granvid.segment.granular.ThreePointModel`, ch. 2's TPE over the whole
   stream, updated outside the object map): the granules of a uniformly coloured body change
   little between frames, so without it only an object's edges would pass the filter
   (``background=False`` gives the literal inputs).
2. **NRS filter** (Eq. 4.3–4.6), for ``c = 1..P``: ``U_c = δ_P ∪ δ_c``, ``I_c = δ_P ∩ δ_c``;
   ``low(O_c)`` = the granules of ``I_c``; ``upp(O_c)`` = the granules of ``U_c`` that meet
   ``I_c`` (the book prints "= ∅"; "≠ ∅" is meant), taken as the connected regions of ``U_c``
   that contain ``I_c`` pixels. All ``P`` maps are kept (:attr:`NRFTTracker.filter_maps`);
   **[decision]** the current frame's object map is the union of the first ``object_maps``
   (default 1: the change ``t−1 → t`` confirmed by ``δ_P``) — the union of all ``P`` maps
   would also hold where the object was during the last ``P`` frames. Objects are split from
   the upper maps (``object_map="upper"``, default: a uniformly coloured body changes only at
   its edges, which are ``I_c``) or from the lower ones (``"lower"``: on crowded real video the
   upper maps join everyone through large changed granules), or **[switch]** (``"granular"``)
   from the granular segmenter's decision on this frame's granules — the variable-precision
   (``κ ≥ beta``) lower approximation of the pixels off the long-horizon three-point
   background (:mod:`granvid.segment.granular`, the project's best foreground on CDnet),
   opened and closed as the foreground baselines do, the background then updated outside it
   (measured on every dev sequence in ``docs/results/ch4.md``: it lifts CDnet highway, not
   TUD-Campus, and loses the synthetic ``occlusion`` and ``random-motion`` scenes, so it is
   not the default). **[decision]** (variable
   precision, ``upper_share``, default 0.7) a granule of ``U_c`` outside ``I_c`` stays in
   ``U_c`` only when at least that share of its pixels are off the background (the
   three-point band test, Eq. 2.8): a large ground or façade granule that a walker's legs
   crossed changes its mean and so enters ``δ_c`` and ``δ_P`` with a few changed pixels, and
   chained every walker and trail into one region; an object's own granules are off the
   background almost entirely. ``0`` is the literal Eq. 4.6.
3. **Filter SNR** (Eq. 4.7) ``20·log10(|low| / (|upp| − |low|))`` and Algorithm 2: too few lower
   pixels → ``T1 *= 0.8``; boundary share above ``max_noise`` → ``T2 *= 1.25``; otherwise an SNR
   below ``snr_min`` → ``P += 2`` (up to ``P_max``). Logged per frame (:attr:`NRFTTracker.log`).
4. **Objects and velocity/acceleration granules** (Eq. 4.8–4.12). The object map's connected
   regions are the detections. Each track keeps its four box corners over the last ``P`` frames;
   ``V = corner_c − corner_{c−1}``, ``A = V_c − V_{c−1}``; the velocity granule ``ℵ_V`` holds the
   shifts within ``ThV`` of the latest one (``ℵ_A`` likewise with ``ThA``); each corner is
   predicted to move by ``mean(ℵ_V) + mean(ℵ_A)``; **[decision]** an acceleration granule
   of fewer than ``accel_min`` (default 2) members adds nothing: ``|ℵ_A| = 1`` — the latest
   change of velocity agrees with no earlier one — is noise by the book's own rule for ``ℵ_V``
   (a one-off jump of a corner would otherwise bend the prediction for the next frames —
   on ``overlap`` seeds 0, 2, 3 MOTA 0.88 / 0.63 / 0.79 → 0.95 / 0.71 / 0.96; ``1`` is the
   literal Eq. 4.12). A new region becomes a track once it has been
   followed for ``P`` frames with ``|ℵ_V| > P/2`` (consistent mover) on ``corners`` of its four
   corners (**[decision]** default 4, every corner; a walking person's feet corners jitter by
   their stride, so 2 suits pedestrians). **[decision]** (``border="free"``, default) a
   corner that lay on the frame's edge in that history is left out (of both counts below)
   while at least one corner is free: an object entering the frame has the corners on the
   entry side held by the edge, then moving once it is in, so on four corners it could not
   show consistent shifts until ``P`` frames after it had fully entered; ``"all"`` counts
   every corner. ``|ℵ_V| = 1`` marks a random (noise) mover:
   **[decision]** a region that showed such a noise shift — ``|ℵ_V| = 1`` on all four corners
   — within its last ``noise_window · P`` frames is not confirmed (a jittering distractor's
   shifts agree by chance now and then, a mover's whole box never stops agreeing), and one
   followed for ``2P`` frames without confirmation is dropped.
5. **Roughness of the location estimate** (Eq. 4.13)
   ``RÕ = 1 − |colorgran(L̃) ∩ colorgran(O_m)| / |colorgran(O_m)|`` over the colour granules
   (Eq. 3.5) of the predicted region ``L̃`` and of the object model ``O_m``.
6. **Intuitionistic entropy** (Eq. 4.14–4.22) when ``RÕ > Th_O`` or several tracks claim one
   region: every granule of the region is resolved between the claiming tracks (and the
   background) by ``EI = (NRE + e^NPE)/(e + 1)`` (SPEC §4.6), with ``NRE = −e·RO·ln RO``,
   ``RO`` from the overlapping cardinality of the model, ``NPO = P'/P`` (share of the last ``P``
   models containing the granule), ``NPR = NPO·|l̃ ∩ L̃|/|l̃|`` and ``NPE = −e·NPR·ln NPR``; a
   granule joins the object when ``EI_B > EI_O`` (``complement="recompute"`` recomputes NRE/NPE
   for the granule put in the background; ``"one-minus"`` uses ``1 − EI_O``).
7. **Identities.** A track whose object is not seen while its predicted location is hidden is
   ``occluded``: its box keeps moving with the prediction and it keeps its id; it ends after
   ``max_missing`` frames without support (default 20: the demo scene's walkers are out of
   sight for up to 17 frames behind its pillar). **[decision]** A moving track that "stops"
   for one frame (no region, its last place still alike) and coasts on the next was missed
   going behind something: that stop's zero step is replaced by the step predicted at it
   (:meth:`NRFTTracker._undo_stop`), so it coasts at its own speed. A stopped track inside a
   confirmed track twice its size is a piece of that object and ends
   (:meth:`NRFTTracker._drop_fragments`).
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit
from scipy.optimize import linear_sum_assignment

from granvid.errors import ParameterError, check_choice
from granvid.granules import SpatioColor
from granvid.granules import _kernels as K
from granvid.segment.granular import ThreePointModel, open_close
from granvid.types import Approximation, Box, Frame, Track, TrackState, as_image, iou_matrix

__all__ = ["NRFTConfig", "NRFTTracker", "intuitionistic_entropy"]

E = math.e
_ALL_CORNERS = np.ones(4, bool)


@dataclass(frozen=True)
class NRFTConfig:
    """The book's parameters (ch. 4) and the decisions documented in the module docstring.

    :meth:`crowd` is the setting measured on TUD-Campus (see ``docs/results/ch4.md``)."""

    thr: float = 30.0
    T1: float = 15.0
    T2: float = 15.0
    P: int = 4
    P_max: int = 8
    ThV: float = 2.0
    ThA: float = 1.5
    accel_min: int = 2
    Th_O: float = 0.5
    thr_c: float = 5.0
    min_area: int = 40
    min_low: int = 20
    max_noise: float = 0.9
    snr_min: float = -6.0
    max_missing: int = 20
    match_iou: float = 0.1
    partial: float = 0.95
    object_maps: int = 1
    background: bool = True
    join: int = 7
    past: str = "background"
    overlap: bool = False
    complement: str = "recompute"
    object_map: str = "upper"  # "upper" | "lower" | "granular" (module docstring, step 2)
    upper_share: float = 0.7
    corners: int = 4
    border: str = "free"
    noise_window: float = 1.0
    beta: float = 0.5  # object_map="granular": the inclusion degree a granule needs
    pace: float = 0.5  # confirmation: a net corner move of at least pace · ThV px per frame

    @classmethod
    def crowd(cls, **overrides) -> NRFTConfig:
        """Pedestrians on real video: finer granules (Thr 15), objects from the lower maps,
        ``ThV`` 4 px, two consistent corners, every corner counted (``border="all"``) and no
        noise window (a walker's box jitters like a noise mover's). Chosen on TUD-Campus
        itself — there MOTA −0.031 / IDF1 0.284 against the defaults' 0 / 0 and the mog2-norfair
        baseline's −0.852 / 0.178 — it fails the synthetic ``occlusion`` and ``appear`` scenes
        and OTB Crossing's walker, so it is not the default."""
        base = {
            "thr": 15.0,
            "object_map": "lower",
            "ThV": 4.0,
            "corners": 2,
            "border": "all",
            "noise_window": 0.0,
        }
        return cls(**{**base, **overrides})

    def __post_init__(self) -> None:
        if self.P < 1 or self.P_max < self.P:
            raise ParameterError(f"need 1 <= P <= P_max, got P={self.P}, P_max={self.P_max}")
        if self.thr <= 0 or self.T1 <= 0 or self.T2 <= 0:
            raise ParameterError("thr, T1 and T2 must be > 0")
        check_choice("object_map", self.object_map, ("upper", "lower", "granular"))
        if not 0.0 <= self.upper_share <= 1.0:
            raise ParameterError(f"upper_share must be in [0, 1], got {self.upper_share}")
        if self.accel_min < 1:
            raise ParameterError(f"accel_min must be >= 1, got {self.accel_min}")
        if not 1 <= self.corners <= 4:
            raise ParameterError(f"corners must be 1..4, got {self.corners}")
        check_choice("border", self.border, ("free", "all"))
        if not 0 < self.beta <= 1 or not self.pace >= 0:
            raise ParameterError(f"need 0 < beta <= 1 and pace >= 0, got {self.beta}, {self.pace}")
        if not self.noise_window >= 0:
            raise ParameterError(f"noise_window must be >= 0, got {self.noise_window}")
        check_choice("complement", self.complement, ("recompute", "one-minus"))


def _ent(x):
    """``−e·x·ln x`` (0 at 0 and 1, maximum 1 at 1/e), elementwise."""
    x = np.asarray(x, np.float64)
    inside = (x > 0.0) & (x < 1.0)
    safe = np.where(inside, x, 0.5)
    return np.where(inside, -E * safe * np.log(safe), 0.0)


def intuitionistic_entropy(ro, npr):
    """``EI = (NRE + e^NPE)/(e + 1)`` with ``NRE = −e·RO·ln RO`` and ``NPE = −e·NPR·ln NPR``
    (SPEC §4.6); ``EI ∈ [1/(e+1), 1]``. Scalars give a float, arrays an array."""
    ei = (_ent(ro) + np.exp(_ent(npr))) / (E + 1.0)
    return float(ei) if ei.ndim == 0 else ei


@njit(cache=True)
def _granule_shift(cs, ThV, ThA, acceleration, min_a):  # pragma: no cover - compiled
    """Eq. 4.8–4.12 for the corner history ``cs`` (``k × 4 × 2``, ``k ≥ 2``): per corner the
    velocity granule ``ℵ_V`` (shifts within ``ThV`` of the latest, L∞), the acceleration
    granule ``ℵ_A`` likewise with ``ThA``; returns the predicted shift ``mean(ℵ_V)`` (+
    ``mean(ℵ_A)`` when ``acceleration``, ``k ≥ 3`` and ``|ℵ_A| ≥ min_a``), ``4 × 2``, and the
    four ``|ℵ_V|`` in corner order."""
    k = cs.shape[0]
    shift = np.zeros((4, 2))
    counts = np.zeros(4, np.int64)
    for q in range(4):
        lx = cs[k - 1, q, 0] - cs[k - 2, q, 0]
        ly = cs[k - 1, q, 1] - cs[k - 2, q, 1]
        n = 0
        sx = 0.0
        sy = 0.0
        for i in range(1, k):
            vx = cs[i, q, 0] - cs[i - 1, q, 0]
            vy = cs[i, q, 1] - cs[i - 1, q, 1]
            if max(abs(vx - lx), abs(vy - ly)) <= ThV:
                n += 1
                sx += vx
                sy += vy
        shift[q, 0] = sx / n
        shift[q, 1] = sy / n
        counts[q] = n
        if acceleration and k >= 3:
            ax_l = lx - (cs[k - 2, q, 0] - cs[k - 3, q, 0])
            ay_l = ly - (cs[k - 2, q, 1] - cs[k - 3, q, 1])
            m = 0
            sx = 0.0
            sy = 0.0
            for i in range(2, k):
                ax = (cs[i, q, 0] - cs[i - 1, q, 0]) - (cs[i - 1, q, 0] - cs[i - 2, q, 0])
                ay = (cs[i, q, 1] - cs[i - 1, q, 1]) - (cs[i - 1, q, 1] - cs[i - 2, q, 1])
                if max(abs(ax - ax_l), abs(ay - ay_l)) <= ThA:
                    m += 1
                    sx += ax
                    sy += ay
            if m >= min_a:
                shift[q, 0] += sx / m
                shift[q, 1] += sy / m
    return shift, counts


@dataclass
class _Track:
    id: int
    box: Box
    mask: np.ndarray | None
    corners: deque = field(default_factory=deque)
    models: deque = field(default_factory=deque)
    areas: deque = field(default_factory=deque)  # pixel counts of ``models``
    colors: tuple[np.ndarray, np.ndarray] | None = None  # model's colour granules, counts
    hits: int = 1
    missing: int = 0
    confirmed: bool = False
    state: TrackState = TrackState.MOVING
    predicted: Box | None = None
    visible: np.ndarray | None = None
    odd: int = 0
    last_noise: int = -(10**9)  # ``hits`` at the last noise shift (|ℵ_V| = 1)
    held: tuple[int, Box] | None = None  # (frame, box) where a coasting track looked stopped
    last_stop: int = -(10**9)  # frame of the last stop
    stop_pred: Box | None = None  # the box predicted at that stop, if it was a lone one
    diag: dict = field(default_factory=dict)


class NRFTTracker:
    """Unsupervised multi-object tracker; ``tracks = tracker.update(frame)`` per frame."""

    def __init__(self, config: NRFTConfig | None = None) -> None:
        self.config = config or NRFTConfig()
        c = self.config
        self._granulator = SpatioColor(c.thr, overlap=c.overlap)
        self._bg = ThreePointModel()
        self._bg_pending: tuple[np.ndarray, np.ndarray] | None = None
        self._frames: deque[np.ndarray] = deque(maxlen=c.P_max + 1)
        self._step = max(1, int(c.thr_c))  # colour-granule bins (Eq. 3.5) and their scratch
        self._table = np.zeros((255 // self._step + 1) ** 3, np.int64)
        self._seen = np.zeros_like(self._table)  # cover test marks, by call number
        self._calls = 0
        self.T1, self.T2, self.P = c.T1, c.T2, c.P
        self._tracks: list[_Track] = []
        self._next_id = 1
        self.log: list[dict] = []
        self.frame_index = -1
        #: boxes (k × 4, x y w h) of the object map's regions in the last frame (step 4's input)
        self.detections = np.zeros((0, 4))

    # -- steps 1-3 --------------------------------------------------------------------------------
    def _filter(self, img: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        """Granule-level temporal inputs and the NRS filter; returns lower and upper masks."""
        H, W = img.shape[:2]
        gran = self._granulator(img)
        P = min(self.P, len(self._frames) - 1)
        frames = list(self._frames)[::-1][: P + 1]  # f_t, f_{t-1}, …
        bands = self._bg.bands if self.config.background else None
        if bands is not None and P >= 1 and gran.indptr is None and img.shape[2] == 3:
            # the hot path: f_t, f_{t−1} and the background in one compiled pass
            flat = [np.ascontiguousarray(f).reshape(H * W, 3) for f in frames[:2]]
            m0, m1, bmean = K.mean_labels_tpe(gran.labels.ravel(), gran.n, *flat, *bands)
            means = [m0, m1]
        else:
            means = gran.means(*frames[: min(self.config.object_maps + 1, P + 1)])
            bmean = None if bands is None else gran.means(self._bg.mu.reshape(H, W, -1))[0]
        if self.config.past != "background" and len(means) < P + 1:
            means.extend(gran.means(*frames[len(means) : P + 1]))
        cur = means[0]
        dP = np.zeros(gran.n, bool)
        if self.config.past != "background":
            for p in range(1, P + 1):
                dP |= np.abs(cur - means[p]).max(axis=1) > self.T2
        if bmean is not None:
            dP |= np.abs(cur - bmean).max(axis=1) > self.T2
        low = np.zeros((H, W), bool)
        upp = np.zeros((H, W), bool)
        # the P filter outputs; those beyond the object map are computed when asked for
        self._fm = (gran, frames, means, dP, self.T1, P)
        # background shares of granules (variable-precision upper maps), filled as needed
        self._share = np.full(gran.n, np.nan) if bands is not None else None
        self._fm_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for c in range(1, min(self.config.object_maps, P) + 1):
            lo_c, up_c = self._filter_map(c)
            low |= lo_c
            upp |= up_c
        low, upp = low.ravel(), upp.ravel()
        nl, nu = np.count_nonzero(low), np.count_nonzero(upp)
        noise = nu - nl
        snr = 20 * math.log10(nl / noise) if nl and noise else (math.inf if nl else -math.inf)
        info = {
            "frame": self.frame_index,
            "granules": gran.n,
            "P": P,
            "T1": self.T1,
            "T2": self.T2,
            "low": nl,
            "upp": nu,
            "snr": snr,
        }
        # Algorithm 2: adapt for the next frame. **[decision]** the book gives no bounds; here
        # T1 ∈ [T1₀/2, T1₀], T2 ∈ [T2₀, 2·T2₀], P ∈ [P₀, P_max], and each drifts back to its
        # initial value when its condition no longer holds (else T2 runs away on scenes whose
        # objects are mostly "boundary" by nature: uniform bodies changing only at their edges)
        c = self.config
        share = noise / nu if nu else 0.0
        if nu and nl < c.min_low:
            self.T1 = max(c.T1 / 2, self.T1 * 0.8)
        else:
            self.T1 = min(c.T1, self.T1 / 0.8)
        if nu and share > c.max_noise:
            self.T2 = min(2 * c.T2, self.T2 * 1.25)
        else:
            self.T2 = max(c.T2, self.T2 / 1.25)
        if nu and nl >= c.min_low and share <= c.max_noise and snr < c.snr_min:
            self.P = min(c.P_max, self.P + 2)
        elif snr > c.snr_min + 6 and self.P > c.P:
            self.P -= 1
        info["noise_share"] = share
        self._gran = gran
        return low.reshape(H, W), upp.reshape(H, W), info

    def _filter_map(self, c: int) -> tuple[np.ndarray, np.ndarray]:
        """``(low(O_c), upp(O_c))`` of the last frame (Eq. 4.3–4.6)."""
        if c in self._fm_cache:
            return self._fm_cache[c]
        gran, frames, means, dP, T1, _ = self._fm
        while len(means) <= c:
            means.extend(gran.means(frames[len(means)]))
        H, W = gran.shape
        dc = np.abs(means[c - 1] - means[c]).max(axis=1) > T1
        Ic = np.empty((H, W), np.bool_)
        Uc = np.empty((H, W), np.uint8)
        up_c = np.zeros((H, W), np.bool_)
        low_in, upp_in = dP & dc, dP | dc
        if self._share is not None and self.config.upper_share > 0:
            # variable precision: outside I_c, U_c keeps the granules mostly off the background
            loose = upp_in & ~low_in
            upp_in &= low_in | (self._shares(loose) >= self.config.upper_share)
        if K.lower_upper_inputs(gran.labels.ravel(), low_in, upp_in, Ic.ravel(), Uc.ravel()):
            n, lab = cv2.connectedComponents(Uc, connectivity=8)
            K.regions_meeting(lab.ravel(), Ic.ravel(), n, up_c.ravel())
        self._fm_cache[c] = (Ic, up_c)
        return self._fm_cache[c]

    def _shares(self, which: np.ndarray) -> np.ndarray:
        """Each granule's share of pixels off the background (the three-point band test,
        Eq. 2.8), computed for the granules of ``which`` not yet known; NaN for the others."""
        need = which & np.isnan(self._share)
        if need.any():
            gran, frames = self._fm[0], self._fm[1]
            img = np.ascontiguousarray(frames[0]).reshape(-1, 3)
            bg = self._bg
            if gran.indptr is None:
                got = K.band_share(gran.labels.ravel(), need, img, *bg.bands, bg.E, bg.sigma_min)
            else:  # overlapping granules: each granule's own pixels
                off = bg.changed(img).reshape(gran.shape + (1,)).astype(np.float32)
                got = gran.means(off)[0][:, 0]
            self._share[need] = got[need]
        return self._share

    @property
    def filter_maps(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The NRS filter's ``P`` outputs ``(low(O_c), upp(O_c))``, ``c = 1..P``, of the last
        frame (Eq. 4.3–4.6)."""
        if not hasattr(self, "_fm"):
            return []
        return [self._filter_map(c) for c in range(1, self._fm[5] + 1)]

    # -- step 4: velocity and acceleration granules ---------------------------------------------
    def _motion(self, t: _Track, *, acceleration: bool = True) -> tuple[np.ndarray, int]:
        """Predicted corner shift (4 × 2) and the ``|ℵ_V|`` that ``corners`` of the corners that
        count reach (all four by default: the smallest corner's)."""
        shift, counts, free = self._granules(t, acceleration)
        return shift, self._reach(counts[free])

    def _reach(self, counts: np.ndarray) -> int:
        """The ``|ℵ_V|`` that ``corners`` of the given corners reach (fewer if fewer count)."""
        ranked = np.sort(counts)
        return int(ranked[ranked.size - min(self.config.corners, ranked.size)])

    def _granules(self, t: _Track, acceleration: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predicted corner shift (4 × 2), the four corners' ``|ℵ_V|`` and which corners count
        (:meth:`_free_corners`)."""
        free = self._free_corners(t)
        if len(t.corners) < 2:
            return np.zeros((4, 2)), np.ones(4, np.int64), free
        cs = np.array(t.corners, np.float64)  # k × 4 × 2
        c = self.config
        shift, counts = _granule_shift(cs, c.ThV, c.ThA, acceleration, c.accel_min)
        return shift, counts, free

    def _free_corners(self, t: _Track) -> np.ndarray:
        """Which of the four corners carry the object's motion: with ``border="free"`` those
        that did not lie on the frame's edge in the track's corner history (a corner held by
        the edge moves with the frame, not the object), unless none is free; else all four."""
        if self.config.border != "free" or not t.corners or not self._frames:
            return _ALL_CORNERS
        H, W = self._frames[-1].shape[:2]
        left = top = right = bottom = False
        for c in t.corners:  # TL, TR, BR, BL: (x0, y0) first, (x1, y1) third
            x0, y0, _, _, x1, y1, _, _ = c.ravel().tolist()
            left, top = left or x0 <= 0.5, top or y0 <= 0.5
            right, bottom = right or x1 >= W - 0.5, bottom or y1 >= H - 0.5
        free = ~np.array([left or top, right or top, right or bottom, left or bottom], dtype=bool)
        return free if free.any() else _ALL_CORNERS

    def _predict(self, t: _Track, W: int, H: int) -> Box:
        """Eq. 4.12 per corner; **[decision]** the four corner moves are averaged into one
        translation of the last box (a partly hidden object keeps its size), and while the track
        coasts (occluded) the acceleration term is left out (constant velocity), so repeated
        predictions do not compound it. With ``border="free"`` only the corners the frame's
        edge did not hold are averaged (a held corner's zero shift is the frame's, not the
        object's)."""
        shift, _, free = self._granules(t, t.state != TrackState.OCCLUDED)
        # averaged in Python: a NumPy mean over four rows costs more than the rest of the step
        moves = [m for m, f in zip(shift.tolist(), free.tolist()) if f]
        dx = sum(m[0] for m in moves) / len(moves)
        dy = sum(m[1] for m in moves) / len(moves)
        return t.box.shifted(dx, dy)

    # -- step 5: roughness of the location estimate --------------------------------------------
    def _colorgran(
        self, img: np.ndarray, mask: np.ndarray, box: Box
    ) -> tuple[np.ndarray, np.ndarray]:
        """Colour granules (Eq. 3.5, bins of ``thr_c`` per channel) of the masked pixels, as
        sorted codes, with their pixel counts; ``box`` is the mask's tight box (only the
        pixels inside it are read)."""
        H, W = mask.shape
        rs, cs = box.pixel_slices(W, H)
        win = np.ascontiguousarray(img[rs, cs]).reshape(-1, 3)
        return K.color_granule_counts(win, mask[rs, cs].ravel(), self._step, self._table)

    def _roughness(self, img: np.ndarray, t: _Track, pred: Box) -> float:
        """Eq. 4.13, ``RÕ = 1 − |colorgran(L̃) ∩ colorgran(O_m)| / |colorgran(O_m)|``, with
        **[decision]** each model granule weighted by its pixels (textured objects have many
        rare colour granules that come and go with noise)."""
        H, W = img.shape[:2]
        if t.colors is None or not t.colors[1].sum():
            return 0.0
        keys, counts = t.colors
        rs, cs = pred.pixel_slices(W, H)
        self._calls += 1
        w = K.color_granules_cover(
            img,
            rs.start,
            rs.stop,
            cs.start,
            cs.stop,
            self._step,
            keys,
            counts,
            self._seen,
            self._calls,
        )
        return 1.0 - w / int(counts.sum())

    # -- step 6: intuitionistic entropy -----------------------------------------------------------
    def _ei(
        self,
        t: _Track,
        ri: np.ndarray,
        inv: np.ndarray,
        size: np.ndarray,
        W: int,
        pred: Box,
        shift: np.ndarray,
        nm: int,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``EI_O`` and ``EI_B`` for track ``t`` of every granule of a region at once: ``ri`` its
        flat pixel indices, ``inv`` each pixel's granule (0..G−1), ``size`` the granules'
        pixel counts in the region; ``nm`` is the model's pixel count."""
        G = size.size
        inside = np.bincount(inv, t.mask.ravel()[ri], G) if t.mask is not None else np.zeros(G)
        ro = 1.0 - (max(nm, 1) - inside) / max(nm, 1)  # RO = 1 − ‖O_m − ℵ‖/‖O_m‖
        npo = np.zeros(G)
        for m in t.models:  # P': the models holding most of the granule
            npo += np.bincount(inv, m.ravel()[ri], G) * 2 > size
        npo /= max(len(t.models), 1)
        ys, xs = np.divmod(ri, W)
        d = shift.mean(axis=0)
        xs2, ys2 = xs + d[0], ys + d[1]
        hit = (xs2 >= pred.x) & (xs2 < pred.x1) & (ys2 >= pred.y) & (ys2 < pred.y1)
        frac = np.bincount(inv, hit, G) / size  # |l̃ ∩ L̃| / |l̃|
        npr = npo * frac
        ei_o = intuitionistic_entropy(ro, npr)
        if self.config.complement == "one-minus":
            return ei_o, 1.0 - ei_o
        return ei_o, intuitionistic_entropy(1.0 - ro, (1.0 - npo) * (1.0 - frac))

    # -- the per-frame algorithm ------------------------------------------------------------------
    def update(self, frame: Frame | np.ndarray) -> list[Track]:
        """Process one frame; returns the confirmed tracks (moving, stopped or occluded)."""
        img = as_image(frame)
        if img.ndim != 3 or img.shape[2] != 3:
            raise ParameterError(f"NRFT needs RGB frames (H×W×3), got shape {img.shape}")
        if img.dtype != np.uint8:  # 8-bit colour granules (Eq. 3.5) and masks
            img = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        else:  # the last P frames are kept: a copy, the caller may reuse its frame buffer
            img = img.copy()
        H, W = img.shape[:2]
        if self._frames and self._frames[-1].shape != img.shape:
            raise ParameterError(
                f"frame size changed from {self._frames[-1].shape[1::-1]} to {(W, H)}"
            )
        self.frame_index = frame.index if isinstance(frame, Frame) else self.frame_index + 1
        self._frames.append(img)
        if len(self._frames) < 2:
            self.log.append({"frame": self.frame_index, "note": "first frame: no motion yet"})
            return []
        if self._bg_pending is not None:
            prev, fg = self._bg_pending
            self._bg.update(np.ascontiguousarray(prev).reshape(-1, 3), fg)
            self._bg_pending = None
        low, upp, info = self._filter(img)
        gfg = None
        if self.config.object_map == "granular":
            # the granular segmenter's decision (segment/granular.py) on this frame's granules:
            # the variable-precision lower approximation of the pixels off the background
            X = self._bg.changed(np.ascontiguousarray(img).reshape(-1, 3)).reshape(H, W)
            gfg = self._gran.approximate(X, beta=self.config.beta)[0].lower
            self._bg_pending = (img, gfg)  # selective update, as the segmenter's
            gfg = open_close(gfg) > 0
        elif self.config.background:
            # freeze only where something changes now (the lower approximation, dilated): a
            # region that differs from the background but does not move — the ghost of an object
            # that was there when the model started — is absorbed into the background
            fg = cv2.dilate(low.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
            # applied when the next frame arrives: all of this frame's filter maps (also those
            # asked for later, :attr:`filter_maps`) see the background they were computed with
            self._bg_pending = (img, fg)
        # split the object map into objects: **[decision]** regions closer than ``join`` pixels
        # are one object (a car's wheels, windows and body granules change separately)
        k = self.config.join
        omap = upp if self.config.object_map == "upper" else (low if gfg is None else gfg)
        grouped = (
            cv2.dilate(omap.astype(np.uint8), np.ones((k, k), np.uint8))
            if k > 1
            else omap.astype(np.uint8)
        )
        # (BBDT named: OpenCV's default choice with statistics is twice as slow here)
        n, lab, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
            grouped, 8, cv2.CV_32S, cv2.CCL_BBDT
        )
        # each region's pixels, tight box and size are the object map's own, not the dilated
        # grouping's (its boxes were 3 px larger on every side and ``min_area`` counted the
        # dilation)
        stats = K.masked_label_stats(lab, omap, n)
        dets = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= self.config.min_area]
        dboxes = np.array(
            [[stats[k, 0], stats[k, 1], stats[k, 2], stats[k, 3]] for k in dets], float
        ).reshape(-1, 4)
        self.detections = dboxes
        preds = [self._predict(t, W, H) for t in self._tracks]
        for t, p in zip(self._tracks, preds):
            t.predicted = p
        claim: dict[int, list[int]] = {}
        matched_t: set[int] = set()
        if self._tracks and dets:
            pb = np.array([p.as_array() for p in preds])
            iou = iou_matrix(pb, dboxes)
            # an occluded track is re-acquired by a region near its prediction (its centre
            # within one box size), since the prediction drifts while nothing is seen
            pc = pb[:, :2] + pb[:, 2:] / 2
            dc = dboxes[:, :2] + dboxes[:, 2:] / 2
            dist = np.abs(pc[:, None, :] - dc[None, :, :]).max(axis=2)
            reach = np.maximum(pb[:, 2], pb[:, 3])[:, None]
            occl = np.array([t.state == TrackState.OCCLUDED and t.confirmed for t in self._tracks])[
                :, None
            ]
            score = np.where(
                iou >= self.config.match_iou, iou, np.where(occl & (dist <= reach), 0.05, 0.0)
            )
            conf = np.array([t.confirmed for t in self._tracks])
            score = score + conf[:, None] * (score > 0)  # confirmed tracks first
            r, c = linear_sum_assignment(-score)
            for i, j in zip(r, c):
                if score[i, j] > 0:
                    claim.setdefault(j, []).append(i)
                    matched_t.add(i)
            # several confirmed tracks predicted into one region: overlap
            for i in range(len(self._tracks)):
                if i in matched_t or not self._tracks[i].confirmed:
                    continue
                j = int(np.argmax(score[i]))
                if score[i, j] > 0:
                    claim.setdefault(j, []).append(i)
                    matched_t.add(i)
            # a region claimed by a confirmed track is no new object: drop tentative claimants
            for idxs in claim.values():
                if any(self._tracks[i].confirmed for i in idxs):
                    for i in [i for i in idxs if not self._tracks[i].confirmed]:
                        idxs.remove(i)
                        self._tracks[i].missing = 99
        used_d = set(claim)
        for j, idxs in claim.items():
            region = lab == dets[j]
            if len(idxs) == 1:
                self._assign(img, self._tracks[idxs[0]], region)
            else:
                self._resolve([self._tracks[i] for i in idxs], region)
        for i, t in enumerate(self._tracks):
            if i not in matched_t:
                self._unseen(img, t)
        for j, k in enumerate(dets):
            if j not in used_d:
                self._spawn(lab == k)
        self._tracks = [t for t in self._tracks if self._alive(t)]
        self._drop_fragments()
        info["tracks"] = sum(t.confirmed for t in self._tracks)
        self.log.append(info)
        snr = info["snr"] if math.isfinite(info["snr"]) else None
        return [self._public(t, low, snr) for t in self._tracks if t.confirmed]

    def _remember(self, t: _Track, mask: np.ndarray, img: np.ndarray) -> None:
        box = Box.from_mask(mask)
        if box is None:
            return
        if t.state == TrackState.OCCLUDED and len(t.corners) >= 2:
            # re-acquired after an occlusion: **[decision]** re-anchor the corner history at the
            # observed box so the coasting velocity carries on instead of a jump
            v = np.asarray(t.corners[-1]) - np.asarray(t.corners[-2])
            off = box.corners - v - np.asarray(t.corners[-1])
            t.corners = deque(np.asarray(c) + off for c in t.corners)
        t.box, t.mask = box, mask
        t.corners.append(box.corners)
        t.models.append(mask)
        t.areas.append(int(np.count_nonzero(mask)))
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        while len(t.models) > self.P:
            t.models.popleft()
            t.areas.popleft()
        t.colors = self._colorgran(img, mask, box)

    def _assign(self, img: np.ndarray, t: _Track, region: np.ndarray) -> None:
        """One region for one track. Step 5: when the predicted location's colour granules do
        not match the model (``RÕ > Th_O``) or the region lost part of the model's area, an
        occlusion is suspected: step 6 resolves the region's granules and the object's location
        is the prediction (so a partly hidden object keeps its full box); else the region is the
        object."""
        pred = t.predicted or t.box
        ro = self._roughness(img, t, pred)
        t.diag = {"roughness": ro}
        area = np.count_nonzero(region)
        # reference size: the median of the last P models (one bad frame does not redefine it)
        model_area = int(statistics.median(t.areas)) if t.areas else area
        partial = area < self.config.partial * model_area
        grown = area > model_area / self.config.partial
        t.hits += 1
        t.missing = 0
        if partial or grown:
            t.odd += 1
        else:
            t.odd = 0
        # a size change that lasts P frames is the object's new size, not an occlusion
        if t.confirmed and t.odd <= self.P and (ro > self.config.Th_O or partial or grown):
            vis = self._entropy_mask([t], region)[0]
            t.diag.update(
                {
                    "suspected": "occlusion" if partial else ("merge" if grown else "roughness"),
                    "visible": np.count_nonzero(vis),
                }
            )
            va = np.count_nonzero(vis)
            if grown and self.config.partial * model_area <= va <= model_area / self.config.partial:
                region = vis  # the granules that belong to the object
            else:
                self._coast(t, seen=True)
                t.visible = vis
                return
        self._remember(t, region, img)
        t.visible = region
        prev = np.array(t.corners)[-2] if len(t.corners) >= 2 else None
        moved = prev is not None and np.abs(t.corners[-1] - prev).max() > 0.5
        t.state = TrackState.MOVING if moved else TrackState.STOPPED
        self._confirm(t)

    def _resolve(self, ts: list[_Track], region: np.ndarray) -> None:
        """Overlap: split the region's granules between the claiming tracks (step 6)."""
        for t in ts:
            t.diag = {}
        masks = self._entropy_mask(ts, region)
        for t, m in zip(ts, masks):
            t.diag.update({"overlap": True, "pixels": np.count_nonzero(m)})
            # **[decision]** while objects overlap, each keeps its predicted box (its size and
            # velocity from before the overlap) and only its visible granules are reported; the
            # models are not relearnt from a merged region, so identities survive the crossing
            self._coast(t, seen=np.count_nonzero(m) >= self.config.min_area // 2)
            t.visible = m if m.any() else None
            t.hits += 1

    def _entropy_mask(self, ts: list[_Track], region: np.ndarray) -> list[np.ndarray]:
        """Assign each granule of ``region`` to the track whose ``EI_B − EI_O`` is largest and
        positive (else to the background)."""
        H, W = region.shape
        ri = np.flatnonzero(region)
        out = [np.zeros(H * W, bool) for _ in ts]
        if ri.size == 0:
            return [o.reshape(H, W) for o in out]
        _, inv, size = np.unique(
            self._gran.labels.ravel()[ri], return_inverse=True, return_counts=True
        )
        scores = np.empty((len(ts), size.size))
        for k, t in enumerate(ts):
            nm = np.count_nonzero(t.mask) if t.mask is not None else 0
            ei_o, ei_b = self._ei(t, ri, inv, size, W, t.predicted or t.box, self._motion(t)[0], nm)
            scores[k] = ei_b - ei_o
            t.diag["ei_o"], t.diag["ei_b"] = float(ei_o.mean()), float(ei_b.mean())
        best = np.argmax(scores, axis=0)  # the first of equal scores, as a loop would keep
        best[scores[best, np.arange(size.size)] <= 0] = -1
        owner = best[inv]
        for k, t in enumerate(ts):
            out[k][ri[owner == k]] = True
            # the entropy step's outcome: granules resolved, and how many joined this object
            t.diag["ei_granules"] = int(size.size)
            t.diag["ei_object"] = int(np.count_nonzero(best == k))
        return [o.reshape(H, W) for o in out]

    def _coast(self, t: _Track, *, seen: bool = False) -> None:
        """Move the track to its predicted location (occlusion); ``seen`` when part of it is
        still visible (then it is not counted as missing)."""
        self._undo_stop(t)
        pred = t.predicted or t.box
        t.box = pred
        t.corners.append(pred.corners)
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        if not seen:
            t.missing += 1
            t.visible = None
        t.state = TrackState.OCCLUDED

    def _unseen(self, img: np.ndarray, t: _Track) -> None:
        """No region for this track. **[decision]** If its last location still looks like its
        model (``RÕ ≤ Th_O / 2`` there, and no worse than at the prediction — strictly better
        for a track that was moving) the object has stopped: it stays put (a motion-based filter
        does not see still objects). Otherwise it is hidden and coasts along its prediction
        (``occluded``). A track already coasting must pass that test on two frames in a row at
        the same place, and then stops there: half behind an occluder its last box still looks
        like the model for one frame, and a stop there slowed the coasting box (occlusion seed
        2 drifted 10 px), while an object that stops as it is hidden stays alike frame after
        frame."""
        if not t.confirmed:
            t.missing += 1
            return
        held, t.held = t.held, None
        if t.state == TrackState.OCCLUDED and held and held[0] == self.frame_index - 1:
            r = self._roughness(img, t, held[1])
            if r <= self.config.Th_O / 2:  # still there: it stopped where it was last frame
                self._retake_step(t, held[1])  # not the coasting step
                self._stop(t, r)
                return
        stay = self._roughness(img, t, t.box)
        moved = self._roughness(img, t, t.predicted or t.box)
        # a moving track needs its last place to match strictly better than the predicted one: a
        # tie (both windows hold the model's colours) is no evidence that it stopped
        better = stay < moved if t.state == TrackState.MOVING else stay <= moved
        if stay <= self.config.Th_O / 2 and better:
            if t.state != TrackState.OCCLUDED:
                self._stop(t, stay)
                return
            t.held = (self.frame_index, t.box)
        self._coast(t)

    def _undo_stop(self, t: _Track) -> None:
        """**[decision]** A moving track that stopped on the last frame and now coasts (hidden,
        or only partly seen) did not stop: its last region was missed as it went behind
        something. The stop's zero step in the corner history becomes the step predicted at the
        stop, and the prediction is made again, so the track coasts at the speed it had (demo
        scene seed 0: the second walker coasted behind the pillar at 1.4 px/frame instead of 2
        and was lost). Only for a lone stop (none in the ``P`` frames before it): an object
        found every other frame has a history of stops and double steps, whose velocity granule
        holds only the double steps — coasting on it would go twice as fast."""
        sp, t.stop_pred = t.stop_pred, None
        if t.state != TrackState.STOPPED or sp is None or t.last_stop != self.frame_index - 1:
            return
        self._retake_step(t, sp)  # the predicted step, not the stop
        H, W = self._frames[-1].shape[:2]
        t.predicted = self._predict(t, W, H)

    @staticmethod
    def _retake_step(t: _Track, box: Box) -> None:
        """Revise the last frame's step once this frame says what it was: the track was at
        ``box`` then (a coast that was a stop, :meth:`_unseen`; a stop that was a coast,
        :meth:`_undo_stop`)."""
        t.corners[-1] = box.corners
        t.box = box

    def _stop(self, t: _Track, roughness: float) -> None:
        """The object stands still at ``t.box``: a zero shift in its corner history."""
        lone = self.frame_index - t.last_stop > self.P
        # undone (:meth:`_undo_stop`) if the track coasts on the next frame
        t.stop_pred = t.predicted if t.state == TrackState.MOVING and lone else None
        t.last_stop = self.frame_index
        t.corners.append(t.box.corners)
        while len(t.corners) > self.P + 1:
            t.corners.popleft()
        t.state = TrackState.STOPPED
        t.missing = 0
        t.diag = {"roughness": roughness, "stopped": True}

    def _spawn(self, region: np.ndarray) -> None:
        box = Box.from_mask(region)
        if box is None:
            return
        t = _Track(self._next_id, box, region)
        self._next_id += 1
        t.corners.append(box.corners)
        t.models.append(region)
        t.areas.append(int(np.count_nonzero(region)))
        t.colors = self._colorgran(self._frames[-1], region, box)
        self._tracks.append(t)

    def _confirm(self, t: _Track) -> None:
        """A region becomes a track after ``P`` frames when ``|ℵ_V| > P/2`` (consistent
        shifts), no noise shift (``|ℵ_V| = 1`` on every corner: the box's latest move agrees
        with none of its earlier ones) was seen in its last ``noise_window · P`` frames, and
        **[decision]** the region is displaced — its corners' net move over the history is at
        least ``pace · ThV`` px/frame (``pace`` 0.5) — so a jittering distractor, whose shifts
        may agree by chance but cancel out, stays noise (the mean of the agreeing shifts alone
        let one through once its prediction was steadied by ``accel_min``). With
        ``border="free"`` the corners held by the frame's edge do not count (module docstring,
        step 4)."""
        if t.confirmed:
            return
        _, counts, free = self._granules(t, acceleration=False)
        nv = self._reach(counts[free])
        if counts[free].max() == 1 and len(t.corners) >= 3:  # |ℵ_V| = 1 everywhere: noise
            t.last_noise = t.hits
        if t.hits < self.P or t.hits - t.last_noise < self.config.noise_window * self.P:
            return
        cs = np.array(t.corners, np.float64)
        pace = (cs[-1] - cs[0])[free].mean(axis=0) / (len(cs) - 1)  # net px/frame
        if nv > self.P / 2 and np.abs(pace).max() >= self.config.ThV * self.config.pace:
            t.confirmed = True

    def _drop_fragments(self) -> None:
        """**[decision]** A stopped track whose box lies (≥ 90 %) inside the box of a confirmed
        track at least twice its size ends: it is a piece of that object (a car's wheel found
        before its body), and its "stop" only says that the object's colours are still there.
        A truly still object that something larger passes in front of is hidden, not alike,
        so it coasts as ``occluded`` and is kept (``sudden-change`` seed 3: the wheel of the
        stopped car stayed as a second, stopped track for 100 frames once tracks coasted for
        20 frames)."""
        conf = [t for t in self._tracks if t.confirmed]
        pieces = {
            id(t)
            for t in conf
            if t.state == TrackState.STOPPED
            and any(
                u is not t
                and u.box.area >= 2 * t.box.area
                and u.box.overlap(t.box) >= 0.9 * t.box.area
                for u in conf
            )
        }
        if pieces:
            self._tracks = [t for t in self._tracks if id(t) not in pieces]

    def _alive(self, t: _Track) -> bool:
        if not t.confirmed:
            if t.missing > 1:
                return False
            if t.hits >= 2 * self.P:  # never moved consistently: a random (noise) mover
                return False
            return True
        if t.missing > self.config.max_missing:
            return False
        H, W = self._frames[-1].shape[:2]
        inside = t.box.clip(W, H).area / max(t.box.area, 1e-9)
        return t.missing == 0 or inside > 0.5  # a coasting track that leaves the frame ends

    def _public(self, t: _Track, low: np.ndarray, snr: float | None) -> Track:
        """The Track given out; its diagnostics: the frame's filter SNR (Eq. 4.7), the location
        roughness RÕ (Eq. 4.13) and, when step 6 ran, the mean ``EI_O``/``EI_B`` over the
        region's granules and how many of them joined the object."""
        v = t.visible
        ap = Approximation(v & low, v) if v is not None and v.any() else None
        diag = {"snr": snr, **t.diag}
        return Track(t.id, t.box, t.state, ap, predicted_box=t.predicted, diagnostics=diag)
