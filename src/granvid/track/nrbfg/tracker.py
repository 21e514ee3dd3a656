"""The per-frame algorithm of the rule-base trackers (:mod:`granvid.track.nrbfg` states every
step and reading)."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit
from scipy.optimize import linear_sum_assignment

from granvid.errors import ParameterError
from granvid.granules import Granulation, SpatioColor, SpatioTemporal, color_granules
from granvid.rough import FlowGraph
from granvid.segment.granular import open_close, regions
from granvid.track.nrbfg.config import RuleBaseConfig
from granvid.track.nrbfg.rulebase import (
    GRANULE_VALUES,
    PIXEL_VALUES,
    RuleBase,
    granule_relations,
    reduced_prb,
)
from granvid.types import Approximation, Box, Frame, Track, TrackState, as_image, iou_matrix

__all__ = [
    "RuleBaseTracker",
    "PRB_ATTRIBUTES",
    "GRANULE_ATTRIBUTES",
    "label_objects",
    "differences",
]

#: PRB's condition attributes (SPEC §3.2), RGB-D and RGB-only
PRB_ATTRIBUTES = {True: ("T_RGB", "T_D", "RGB_V", "D_V", "Sp_L"), False: ("T_RGB", "RGB_V", "Sp_L")}
#: NGrRB's condition attributes (SPEC §3.3), RGB-D and RGB-only
GRANULE_ATTRIBUTES = {True: ("sp-tmp", "RGB", "D"), False: ("sp-tmp", "RGB")}


def label_objects(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unsupervised labelling of Eq. 3.6-3.7 from the binarized differences ``tau``
    (``P × H × W``, ``tau[p-1] = |f_t − f_{t−p}| > th``): ``low(O) = ∩_p τ_p`` (changed against
    every one of the last ``P`` frames) and ``upp(O) = low(O) ∪ τ_P``."""
    low = np.logical_and.reduce(tau, axis=0)
    return low, low | tau[-1]


class ColourModel:
    """A model's colour granules (Eq. 3.5, :func:`granvid.granules.color_granules` over the
    model's pixels, ``thr_c`` per channel) and the test of whether a pixel's colour lies in one
    of them: each channel's value in a granule ``[seed, seed + thr_c]`` of that channel, and
    the channels' granules together one the model holds. Values are 0..255 (a depth map is one
    channel)."""

    def __init__(self, pixels: np.ndarray, thr_c: float) -> None:
        px = np.asarray(pixels)
        px = px[:, None] if px.ndim == 1 else px
        px = np.ascontiguousarray(px, np.uint8 if px.dtype == np.uint8 else np.int64)
        # a channel's granules depend on the set of its values only (Eq. 3.5 per channel)
        seeds = [
            color_granules(np.flatnonzero(np.bincount(px[:, c], minlength=256)), thr_c).seeds[0]
            for c in range(px.shape[1])
        ]
        v = np.arange(256)
        self.shape = tuple(max(len(s), 1) for s in seeds)
        size = int(np.prod(self.shape))
        stride = np.cumprod((1, *self.shape[:0:-1]))[::-1]  # row-major strides of the codes
        # per channel: each value's granule times its stride, ``size`` (no granule) in none
        self.tables = np.empty((len(seeds), 256), np.int64)
        for c, s in enumerate(seeds):
            i = np.searchsorted(s, v, side="right") - 1
            inside = (i >= 0) & (v <= s[np.maximum(i, 0)] + thr_c) if s.size else i < -1
            self.tables[c] = np.where(inside, i * stride[c], size)
        if size * len(seeds) < 2**31:  # codes fit 32 bits: smaller tables, faster lookups
            self.tables = self.tables.astype(np.int32)
        # the joint granules of the model's own colours (every value lies in its channel's)
        self.member = np.zeros(size + 1, bool)  # the last entry: some channel in no granule
        _mark(px, self.tables, self.member)
        self.member[size] = False
        self.granules = int(self.member.sum())

    def contains(self, values: np.ndarray) -> np.ndarray:
        """Whether each pixel of ``values`` (``... × C``, 0..255) is in a granule of the model."""
        v = np.ascontiguousarray(values)
        out = np.empty(v.shape[:-1], bool)
        flat = v.reshape(-1, v.shape[-1])
        if flat.shape[1] == 3:  # RGB: the three lookups unrolled
            t = self.tables
            _contains3(flat, t[0], t[1], t[2], self.member, out.reshape(-1))
        else:
            _contains(flat, self.tables, self.member, out.reshape(-1))
        return out


@njit(cache=True)
def _mark(values, tables, member):  # pragma: no cover - compiled
    """``member[code] = True`` for the joint granule of every pixel of ``values``."""
    size = member.size - 1
    for i in range(values.shape[0]):
        code = 0
        for c in range(values.shape[1]):
            code += tables[c, values[i, c]]
        member[min(code, size)] = True


@njit(cache=True)
def _contains(values, tables, member, out):  # pragma: no cover - compiled
    """``out[i]``: the joint granule of pixel ``i``'s channel values is one of ``member``'s."""
    size = member.size - 1
    for i in range(values.shape[0]):
        code = 0
        for c in range(values.shape[1]):
            code += tables[c, values[i, c]]
        out[i] = member[min(code, size)]


def differences(cur: np.ndarray, prev: list[np.ndarray], th: float):
    """The binarized differences of Eq. 3.6 taken together, without their ``P × H × W`` stack:
    ``cur`` and every frame of ``prev`` (``f_{t−1}`` … ``f_{t−P}``) are uint8, grey (``H × W``)
    or four-channel (``H × W × 4``, RGB and a constant fourth channel, so that a pixel's four
    bytes read as one 32-bit word); ``τ_p`` of a pixel holds when some channel differs by more
    than ``th``. Returns :func:`label_objects`'s ``low(O)`` and ``upp(O)``, ``τ_1`` and
    ``∪_p τ_p`` (bool ``H × W``). OpenCV's vectorized absdiff / threshold / bitwise passes:
    a third of the time of one compiled pass per frame pair at 320×240."""
    thr = float(np.floor(th))  # an integer difference d > th exactly when d > ⌊th⌋
    low = some = first = last = None
    for k, p in enumerate(prev):
        _, m = cv2.threshold(cv2.absdiff(cur, p), thr, 255, cv2.THRESH_BINARY)
        last = (m.view(np.uint32)[..., 0] if m.ndim == 3 else m) != 0  # some channel moved
        if k == 0:
            first, low, some = last, last.copy(), last.copy()
        else:
            np.logical_and(low, last, out=low)
            np.logical_or(some, last, out=some)
    if first is None:
        raise ParameterError("the differences need at least one previous frame")
    return low, low | last, first, some


@njit(cache=True)
def _contains3(values, t0, t1, t2, member, out):  # pragma: no cover - compiled
    """:func:`_contains` for three channels, its lookups unrolled."""
    size = member.size - 1
    for i in range(values.shape[0]):
        code = t0[values[i, 0]] + t1[values[i, 1]] + t2[values[i, 2]]
        out[i] = member[code if code < size else size]


@njit(cache=True)
def _count_in(lab, mask, out):  # pragma: no cover - compiled
    """``out[g]`` += the pixels of label ``g`` in ``mask`` (a bincount of ``lab[mask]``
    without the copy)."""
    for i in range(lab.size):
        if mask[i]:
            out[lab[i]] += 1


@njit(cache=True)
def _seeded_regions(mask, seeds, min_area, seen, queue, out):  # pragma: no cover - compiled
    """Set ``out`` on the 8-connected regions of ``mask`` (``H × W``) that hold a pixel of
    ``seeds`` (flat indices into ``mask``) and have at least ``min_area`` pixels: the regions
    of :func:`granvid.segment.granular.regions` kept by that test, grown from the seeds only
    (each region once; ``seen`` is all False on entry, ``queue`` holds ``H · W`` indices)."""
    H, W = mask.shape
    for s in seeds:
        if seen.flat[s] or not mask.flat[s]:
            continue
        seen.flat[s] = True
        queue[0] = s
        head, tail = 0, 1
        while head < tail:
            p = queue[head]
            head += 1
            y, x = p // W, p % W
            for dy in range(-1, 2):
                yy = y + dy
                if yy < 0 or yy >= H:
                    continue
                for dx in range(-1, 2):
                    xx = x + dx
                    if xx < 0 or xx >= W or not mask[yy, xx] or seen[yy, xx]:
                        continue
                    seen[yy, xx] = True
                    queue[tail] = yy * W + xx
                    tail += 1
        if tail >= min_area:  # the queue holds the whole region
            for i in range(tail):
                out.flat[queue[i]] = True


@njit(cache=True)
def _spread_boxes(stats, small, s, out):  # pragma: no cover - compiled
    """Set the pixels of every region's box (``stats`` rows x, y, w, h, area; row 0 the
    background) of at least ``small`` px, scaled by ``s`` about its centre; the pixels whose
    centres lie in the clipped box, as :meth:`granvid.types.Box.pixel_slices` (the same float
    operations)."""
    H, W = out.shape
    for k in range(1, stats.shape[0]):
        if stats[k, 4] < small:
            continue
        x, y, w, h = float(stats[k, 0]), float(stats[k, 1]), float(stats[k, 2]), float(stats[k, 3])
        bx, by, bw, bh = x + w / 2 - s * w / 2, y + h / 2 - s * h / 2, s * w, s * h
        x0, y0 = min(max(bx, 0.0), W), min(max(by, 0.0), H)
        x1, y1 = min(max(bx + bw, 0.0), W), min(max(by + bh, 0.0), H)
        cy1, cx1 = y0 + (y1 - y0), x0 + (x1 - x0)  # Box.from_xyxy, then its y1 / x1
        r0, r1 = int(np.floor(y0 + 0.5)), int(np.floor(cy1 + 0.5))
        c0, c1 = int(np.floor(x0 + 0.5)), int(np.floor(cx1 + 0.5))
        out[r0 : max(r1, r0), c0 : max(c1, c0)] = True


@dataclass
class _Models:
    """What the rule bases compare against (SPEC §3.1): the colour granules (Eq. 3.5) of the
    object model's RGB values and of its depth values."""

    colors: ColourModel
    depth: ColourModel | None


@dataclass
class _Track:
    id: int
    box: Box
    hits: int = 1
    missing: int = 0


class RuleBaseTracker:
    """Unsupervised tracking by rough rule bases (book ch. 3): ``tracks = tr.update(frame)``,
    or ``tr.update(frame, depth)`` for RGB-D video; the variant is ``config.variant``."""

    def __init__(self, config: RuleBaseConfig | None = None) -> None:
        self.config = c = config or RuleBaseConfig()
        self._frames: deque[np.ndarray] = deque(maxlen=c.P + 1)  # uint8 gray or RGBA
        self._depths: deque[np.ndarray] = deque(maxlen=2)
        self._history: deque[dict] = deque(maxlen=c.P)  # the last P frames, for relearning
        self._gran = SpatioColor(c.thr)
        self._volume = SpatioTemporal(c.P) if c.sptmp == "granules" else None
        self._moving: Granulation | None = None  # the frame's 3-D granules (``sptmp="granules"``)
        self.models: _Models | None = None
        self.rules: RuleBase | None = None
        self.graph: FlowGraph | None = None  # the training flow graph (NRBFG)
        self._trained_nodes: list[np.ndarray] = []  # its node σ per layer, on every value
        self.has_depth: bool | None = None
        self._tracks: list[_Track] = []
        self._next_id = 1
        self.frame_index = -1
        self.trained_at: int | None = None
        #: model updates made after the first learning (RU: every frame; NRBFG: Algorithm 1's)
        self.updates = 0
        #: per frame: its coverage (granule variants), the attributes updated, the flow-graph test
        self.log: list[dict] = []
        #: boxes (k × 4, x y w h) of the frame's object regions
        self.detections = np.zeros((0, 4))

    # -- attributes -------------------------------------------------------------------------------
    def _learn_models(
        self, img: np.ndarray, depth: np.ndarray | None, core: np.ndarray, which: set[str]
    ) -> None:
        """(Re)learn the named models from the object pixels ``core``: the colour granules of
        their RGB and depth values (SPEC §3.1: the values of ``low(O)`` are the model's core)."""
        thr_c = self.config.thr_c
        if "RGB" in which:
            colors = ColourModel(img[core], thr_c)
            if self.models is None:
                self.models = _Models(colors, None)
            else:
                self.models.colors = colors
        if "D" in which and depth is not None:
            assert self.models is not None
            self.models.depth = ColourModel(depth[core], thr_c)

    def _location(self, diff: np.ndarray, H: int, W: int) -> np.ndarray:
        """``Sp_L``: the probable location, the boxes of the difference regions between
        successive frames scaled by ``spread`` about their centres (SPEC §3.2). **[decision]**
        changed pixels within ``join`` px of each other are one difference region (an object's
        leading and trailing edges change, its uniform middle does not); last frame's objects
        are not added, or a region decided object would widen the location it is decided in,
        frame after frame."""
        k = self.config.join
        grouped = cv2.dilate(diff.view(np.uint8), np.ones((k, k), np.uint8)) if k > 1 else diff
        n, _, stats = regions(grouped)
        out = np.zeros((H, W), bool)
        _spread_boxes(stats, max(4, self.config.min_area // 4), float(self.config.spread), out)
        return out

    def _pixel_codes(self, img, depth, tau, d_change, spl) -> np.ndarray:
        """PRB's attributes per pixel (``H × W × m``, codes 0/1 in :data:`PRB_ATTRIBUTES`)."""
        assert self.models is not None
        rgb_v = self.models.colors.contains(img)
        cols = [tau[0], rgb_v, spl]
        if self.has_depth:
            assert self.models.depth is not None and depth is not None
            d_v = self.models.depth.contains(depth[..., None])
            cols = [tau[0], d_change, rgb_v, d_v, spl]
        return np.stack(cols, axis=-1).view(np.uint8)

    def _sptmp(self, tau: np.ndarray, spl: np.ndarray) -> np.ndarray:
        """The spatio-temporal model region inside the probable location (``config.sptmp``):
        the pixels changed against some of the last ``P`` frames, or those of the moving 3-D
        spatio-temporal granules (Eq. 3.2-3.4) in any of the ``P`` planes."""
        if self._moving is None:
            return tau[1] & spl
        g = self._moving
        moving = g.mean[:, 0] >= g.params["thr_t"]
        return np.logical_or.reduce(moving[g.labels], axis=0) & spl

    def _granule_codes(self, img, depth, sptmp, labels, n, cache=None) -> np.ndarray:
        """NGrRB's attributes per granule (``n × m``, codes of :data:`GRANULE_VALUES`):
        ``ℵsp-tmp`` against the spatio-temporal region (:meth:`_sptmp`), ``ℵRGB`` / ``ℵD``
        against the pixels whose colour / depth lies in a granule of the model. ``cache`` (a
        frame's record) holds what does not depend on the models: the ``ℵsp-tmp`` codes and
        the granules' sizes."""
        assert self.models is not None
        c = self.config
        if cache is not None and "sp" in cache:
            sp, size = cache["sp"], cache["size"]
        else:
            size = np.bincount(labels.ravel(), minlength=n)
            sp = granule_relations(labels, n, sptmp, c.be, c.nb, size)
            if cache is not None:
                cache["sp"], cache["size"] = sp, size
        rgb = self.models.colors.contains(img)
        cols = [sp, granule_relations(labels, n, rgb, c.be, c.nb, size)]
        if self.has_depth:
            assert self.models.depth is not None and depth is not None
            dm = self.models.depth.contains(depth[..., None])
            cols.append(granule_relations(labels, n, dm, c.be, c.nb, size))
        return np.stack(cols, axis=1)

    def _learn_rules(self, codes: np.ndarray, labels: np.ndarray) -> None:
        attrs = (PRB_ATTRIBUTES if self._pixel else GRANULE_ATTRIBUTES)[bool(self.has_depth)]
        if self._pixel:
            values = [PIXEL_VALUES["T" if a.startswith("T") else "V"] for a in attrs]
        else:
            values = [GRANULE_VALUES] * len(attrs)
        self.rules = RuleBase.learn(attrs, values, codes, labels)

    @property
    def _pixel(self) -> bool:
        return self.config.variant == "prb"

    # -- the flow graph (NRBFG, SPEC §3.4) --------------------------------------------------------
    def _flow_graph(
        self, codes: np.ndarray, labels: np.ndarray, dec: np.ndarray | None = None
    ) -> FlowGraph:
        """Layers: the labelled input (O / B) → each granular attribute's value → whether the
        rule base decided the granule as labelled (correct / wrong); ``φ`` counts granules.
        ``dec``: the rule base's decisions of ``codes``, when already made."""
        names, vals = self._graph_layers()
        cnt = self._counts(codes, labels, dec)
        return FlowGraph.from_counts(cnt, values=vals, layer_names=names)

    def _counts(self, codes: np.ndarray, labels: np.ndarray, dec: np.ndarray | None) -> np.ndarray:
        """The flow graph's table as its count tensor (``2 × values … × 2``): the granules'
        rows counted, not a loop over granules."""
        assert self.rules is not None
        if dec is None:
            dec, _, _ = self.rules.apply(codes)
        shape = (2, *self.rules.shape, 2)
        row = labels.astype(np.int64)  # each granule's cell of the count tensor, row-major
        for j in range(codes.shape[1]):
            row = row * shape[j + 1] + codes[:, j]
        row = row * 2 + (dec == labels)
        return np.bincount(row, minlength=int(np.prod(shape))).reshape(shape)

    def _graph_layers(self) -> tuple[tuple[str, ...], tuple[tuple[str, ...], ...]]:
        """The flow graph's layer names and each layer's values (:meth:`_flow_graph`)."""
        assert self.rules is not None
        names = ("input", *self.rules.attributes, "decision")
        vals = (("B", "O"), *[GRANULE_VALUES] * len(self.rules.attributes), ("wrong", "correct"))
        return names, tuple(v[:n] for v, n in zip(vals, (2, *self.rules.shape, 2)))

    def _full_layers(self, layers=None) -> list[list[tuple[str, str]]]:  # noqa: ANN001
        """Every value of every layer of the flow graph, as its nodes (absent ones σ 0);
        ``layers``: :meth:`_graph_layers`' result, when already at hand."""
        names, vals = layers or self._graph_layers()
        return [[(nm, v) for v in vs] for nm, vs in zip(names, vals)]

    def _adapt(self, codes: np.ndarray, labels: np.ndarray, dec: np.ndarray) -> list[str]:
        """Algorithm 1: compare the expected flow graph (the training graph with this frame's
        input ratio, Eq. 3.11-3.12) with this frame's test graph through the mutual dependency
        ``μ = σ_expected / σ_test`` (Eq. 3.13). No update while ``μ`` of both decision nodes is
        within ``tol`` of 1; otherwise the attributes whose branches have ``|μ − 1| > delta``
        are the ones to update. **[decision]** A node or branch that carries less than
        ``min_share`` of the flow in both graphs is left out (a branch of one or two granules
        comes and goes with noise, and ``μ`` is undefined where one graph lacks it: a branch
        that carries ``min_share`` in one graph and nothing in the other deviates), and a
        decision node deviates only when its share also moved by more than ``min_share`` of
        the flow (the ``wrong`` node holds a few per cent of the granules, so its ratio swings
        with a handful of them: on CDnet highway its median ``|μ − 1|`` was 0.31 while the
        ``correct`` node's was 0.003)."""
        assert self.graph is not None and self.rules is not None
        # σ of both graphs on the same nodes (every value of every layer; absent ones σ 0);
        # the test graph's straight from its count tensor (it is compared, not kept)
        names, vals = self._graph_layers()
        full = self._full_layers((names, vals))
        t_nodes, t_branches = FlowGraph.count_strengths(self._counts(codes, labels, dec))
        g_nodes = self._trained_nodes
        if ((t_nodes[0] > 0) != (g_nodes[0] > 0)).any():  # one class only in one graph
            return list(self.rules.attributes)
        e_nodes, e_branches = self.graph.expected_strengths(t_nodes[0], full)
        eps = self.config.min_share

        def mu(e: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            """μ = e / t (∞ where only ``e`` has flow) and where it is defined."""
            m = np.full_like(e, np.inf)
            np.divide(e, t, out=m, where=t > 0)
            return m, np.maximum(e, t) >= eps

        m_dec, ok_dec = mu(e_nodes[-1], t_nodes[-1])
        present = (g_nodes[-1] > 0) | (t_nodes[-1] > 0)  # decision nodes of either graph
        self.log[-1]["mu"] = {
            v: (round(float(m), 3) if ok else None)
            for v, m, ok, p in zip(vals[-1], m_dec, ok_dec, present) if p
        }  # fmt: skip
        moved = ok_dec & (np.abs(m_dec - 1) > self.config.tol)
        moved &= np.abs(e_nodes[-1] - t_nodes[-1]) > eps
        if not moved.any():
            return []
        bad = set()
        last = len(names) - 1  # the decision layer; layers 1 … last − 1 are the attributes
        for k, (e, t) in enumerate(zip(e_branches, t_branches)):
            m, ok = mu(e, t)
            if (ok & (np.abs(m - 1) > self.config.delta)).any():  # a branch of layers k, k + 1
                bad |= {names[j] for j in (k, k + 1) if 0 < j < last}
        return sorted(bad)

    # -- the per-frame algorithm ------------------------------------------------------------------
    def update(self, frame: Frame | np.ndarray, depth: np.ndarray | None = None) -> list[Track]:
        """Process one frame (RGB, with its depth map for RGB-D video: ``depth`` or the
        :class:`Frame`'s own); returns the tracks seen in it."""
        if depth is None and isinstance(frame, Frame):
            depth = frame.depth  # a paired depth source (``granvid track --depth``)
        img = as_image(frame)
        if img.ndim != 3 or img.shape[2] != 3:
            raise ParameterError(f"the rule-base trackers need RGB frames (H×W×3), got {img.shape}")
        H, W = img.shape[:2]
        if self._frames and self._frames[-1].shape[:2] != (H, W):
            raise ParameterError(
                f"frame size changed from {self._frames[-1].shape[1::-1]} to {(W, H)}"
            )
        if self.has_depth is None:
            self.has_depth = depth is not None
        elif (depth is not None) != self.has_depth:
            raise ParameterError("give a depth map with every frame or with none")
        if depth is not None:
            depth = np.asarray(depth)
            if depth.ndim == 3:
                depth = depth[..., 0]
            if depth.shape != (H, W):
                raise ParameterError(f"depth map {depth.shape} does not match the frame {(H, W)}")
            depth = np.clip(depth, 0, 255).astype(np.int64)
            self._depths.append(depth)
        self.frame_index = frame.index if isinstance(frame, Frame) else self.frame_index + 1
        c = self.config
        img8 = np.ascontiguousarray(img, np.uint8)
        if c.diff == "gray":  # the book's weights, as granvid.granules.temporal_differences
            cur = cv2.cvtColor(img8, cv2.COLOR_RGB2GRAY)
        else:  # a fourth, constant channel: a pixel is one 32-bit word (:func:`differences`)
            cur = cv2.cvtColor(img8, cv2.COLOR_RGB2RGBA)
        self._frames.append(cur)
        if self._volume is not None:
            gray = cur if cur.ndim == 2 else cv2.cvtColor(img8, cv2.COLOR_RGB2GRAY)
            self._moving = self._volume.update(gray)
        info: dict = {"frame": self.frame_index}
        self.log.append(info)
        if len(self._frames) <= c.P:
            info["note"] = f"{len(self._frames)} of the {c.P + 1} frames the labelling needs"
            return []
        # against f_{t-1}, ..., f_{t-P}; ``diff="rgb"``: some colour channel moves by > ``th``
        low, upp, tau1, some = differences(cur, list(self._frames)[-2::-1], c.th)
        tau = (tau1, some)  # what the attributes use of the P differences: τ_1 and ∪_p τ_p
        d_change = None
        if depth is not None:
            d_change = (np.abs(self._depths[-1] - self._depths[0]) > c.th_depth) if len(
                self._depths) > 1 else np.zeros((H, W), bool)  # fmt: skip
        spl = self._location(tau1, H, W)
        if self.models is None:  # step 1: the initial labelling, then the first rule base
            objects = self._label_regions(low, upp)
            if not objects.any():
                info["note"] = "no moving object yet: the rule base waits for one"
                return []
            core = low & objects
            self._learn_models(img, depth, core if core.any() else objects, {"RGB", "D"})
            self.trained_at = self.frame_index
            info["trained"] = True
            if self._pixel:
                codes = self._pixel_codes(img, depth, tau, d_change, spl)
                self._learn_rules(codes.reshape(-1, codes.shape[-1]), objects.ravel())
            else:
                self._history.append(self._record(img, depth, tau, spl, objects, core))
                self._relearn({"RGB", "D", "sp-tmp"}, first=True)
        if self._pixel:
            codes = self._pixel_codes(img, depth, tau, d_change, spl)
            assert self.rules is not None
            obj, cer, cov = self.rules.apply(codes)
            if c.prb_rules == "reduced" or not cov.all():
                red, decided = reduced_prb(codes, bool(self.has_depth))
                obj = red if c.prb_rules == "reduced" else np.where(cov, obj, red & decided)
            certain = obj & (cer >= 1.0)
            info["coverage"] = float(cov.mean())
            return self._track(obj, certain, info)
        rec = self._history[-1] if self.trained_at == self.frame_index else None
        labels, n = (rec["labels"], rec["n"]) if rec else self._granulate(img)
        sptmp = rec["sptmp"] if rec else self._sptmp(tau, spl)
        cache = rec if rec is not None else {}
        codes = self._granule_codes(img, depth, sptmp, labels, n, cache)
        assert self.rules is not None
        dec, cer, cov = self.rules.apply(codes)
        # one gather: 0 background, 1 object, 2 object by a certain rule
        state = (dec & cov).view(np.uint8) + (dec & cov & (cer >= 1.0)).view(np.uint8)
        px = np.take(state, labels)  # the same gather as state[labels], faster
        obj, certain = px > 0, px > 1
        info["coverage"] = float(cov.mean())
        if rec is None and c.variant != "ngrrb":
            evidence = self._label_regions(low, upp) | obj
            new = self._record(img, depth, tau, spl, evidence, (low & evidence) | obj,
                               (labels, n, sptmp), cache)  # fmt: skip
            self._history.append(new)
            if c.variant == "ru":
                which = {"RGB", "D", "sp-tmp"}
            else:
                which = set(self._adapt(codes, new["lab"], dec))
                info["flow_graph"] = "update" if which else "no update"
            if which:
                if c.variant == "nrbfg" and c.update == "ranges":
                    self._relearn_models(which)
                else:
                    self._relearn(which)
                self.updates += 1
            info["updated"] = sorted(which)
        return self._track(obj, certain, info)

    def _granulate(self, img: np.ndarray) -> tuple[np.ndarray, int]:
        g = self._gran(img)
        return g.labels, g.n

    def _record(self, img, depth, tau, spl, evidence, core, granules=None, cache=None) -> dict:
        """What a frame leaves for relearning (its granules, spatio-temporal region, the
        labels of its granules and the model's core pixels): object when at least
        ``label_share`` of a granule is in ``evidence``."""
        labels, n, sptmp = granules if granules else (*self._granulate(img), self._sptmp(tau, spl))
        cache = cache or {}
        sizes = cache["size"] if "size" in cache else np.bincount(labels.ravel(), minlength=n)
        hit = np.zeros(n, np.int64)
        _count_in(labels.ravel(), np.ascontiguousarray(evidence).ravel(), hit)
        with np.errstate(invalid="ignore", divide="ignore"):
            lab = np.where(sizes > 0, hit / sizes, 0.0) >= self.config.label_share
        core = core if core.any() else evidence
        at = np.flatnonzero(core)  # the few core pixels, in raster order (as img[core])
        return {**cache, "img": img, "depth": depth, "labels": labels, "n": n, "sptmp": sptmp,
                "lab": lab, "core_rgb": img.reshape(-1, img.shape[-1])[at],
                "core_d": None if depth is None else depth.ravel()[at]}  # fmt: skip

    def _relearn(self, which: set[str], *, first: bool = False) -> None:
        """Relearn the named models from the cores of the last ``P`` frames (SPEC §3.4: "update
        only those attributes' ranges from the previous P frames"), then the rules from those
        frames' granules, whose attribute values changed (``sp-tmp`` has no model of its own:
        its region is each frame's, so its deviation relearns the rules alone), and NRBFG's
        training flow graph. RU calls this on every frame with every attribute."""
        hist = list(self._history)
        if not first:
            self._relearn_models(which)
        codes = [self._granule_codes(h["img"], h["depth"], h["sptmp"], h["labels"], h["n"], h)
                 for h in hist]  # fmt: skip
        lab = np.concatenate([h["lab"] for h in hist])
        allc = np.concatenate(codes)
        self._learn_rules(allc, lab)
        if self.config.variant == "nrbfg":
            self.graph = self._flow_graph(allc, lab)
            self._trained_nodes = self.graph.strengths(self._full_layers())[0]

    def _relearn_models(self, which: set[str]) -> None:
        """Relearn the named models (``RGB``, ``D``) from the object cores of the last ``P``
        frames; with no object pixel in them the models stay."""
        if not which & {"RGB", "D"}:
            return
        hist = list(self._history)
        imgs = np.concatenate([h["core_rgb"] for h in hist])
        if not imgs.shape[0]:
            return
        deps = np.concatenate([h["core_d"] for h in hist]) if self.has_depth else None
        core = np.ones((imgs.shape[0], 1), bool)
        self._learn_models(imgs[:, None, :], None if deps is None else deps[:, None], core, which)

    # -- objects and identities -------------------------------------------------------------------
    def _label_regions(self, low: np.ndarray, upp: np.ndarray) -> np.ndarray:
        """The objects of a labelling: the connected regions of ``upp(O)`` of at least
        ``min_area`` pixels that hold ``low(O)`` pixels."""
        out = np.zeros(upp.shape, bool)
        seeds = np.flatnonzero(low)  # few: grow only the regions that hold them
        if seeds.size:
            seen = np.zeros(upp.shape, bool)
            queue = np.empty(upp.size, np.int64)
            _seeded_regions(np.ascontiguousarray(upp), seeds, self.config.min_area, seen, queue,
                            out)  # fmt: skip
        return out

    def _track(self, obj: np.ndarray, certain: np.ndarray, info: dict) -> list[Track]:
        """Objects → tracks: the object map's regions (opened and closed) of at least
        ``min_area`` px continue the track whose last box they overlap most (Hungarian on IoU),
        else start one; a track without a region for more than ``max_missing`` frames ends."""
        c = self.config
        fg = open_close(obj) > 0
        n, lab, stats = regions(fg)
        keep = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= c.min_area]
        boxes = np.array([stats[k, :4] for k in keep], float).reshape(-1, 4)
        self.detections = boxes
        match: dict[int, int] = {}
        if self._tracks and len(boxes):
            iou = iou_matrix(np.array([t.box.as_array() for t in self._tracks]), boxes)
            r, col = linear_sum_assignment(-iou)
            match = {int(j): int(i) for i, j in zip(r, col) if iou[i, j] >= c.match_iou}
        out = []
        seen = set()
        for j, k in enumerate(keep):
            box = Box(*boxes[j])
            if j in match:
                t = self._tracks[match[j]]
                moved = max(abs(box.x - t.box.x), abs(box.y - t.box.y),
                            abs(box.x + box.w - t.box.x - t.box.w),
                            abs(box.y + box.h - t.box.y - t.box.h)) > 0.5  # fmt: skip
                t.box, t.hits, t.missing = box, t.hits + 1, 0
                state = TrackState.MOVING if moved else TrackState.STOPPED
            else:
                t = _Track(self._next_id, box)
                self._next_id += 1
                self._tracks.append(t)
                state = TrackState.MOVING
            seen.add(id(t))
            if t.hits < c.min_hits:
                continue
            region = lab == k
            ap = Approximation(region & certain, region)
            out.append(Track(t.id, box, state, ap, diagnostics={"coverage": info.get("coverage")}))
        for t in self._tracks:
            if id(t) not in seen:
                t.missing += 1
        self._tracks = [t for t in self._tracks if t.missing <= c.max_missing]
        info["tracks"] = len(out)
        return out
