"""The granulated convolution of SPEC §6.2: a first convolution layer evaluated once per granule.

An ordinary convolution (stride 1) evaluates each filter at every output cell: ``H′ W′``
evaluations of ``k_h k_w C`` products. Granulated, each filter is evaluated once per granule
of the input frame, at the granule's representative pixel (its top-left pixel; for arbitrary
granules the first pixel in raster order, :attr:`granvid.granules.Granulation.seeds`), and that
response is written to every output cell of the granule's pixels. The cost per filter falls to
``n k_h k_w C`` for ``n`` granules; the granulation sets the "stride", so none is chosen.

Output cell ``(i, j)`` belongs to the granule of input pixel ``(i, j)`` (clamped into the
image when the output is larger than the input); a representative pixel is clamped into the
output's anchor range (**[reconstruction]** SPEC §6.2). So with one-pixel granules the layer is
exactly the wrapped convolution. Only the granules that own an output cell are evaluated.
Overlapping granulations are taken by their ``labels`` (each pixel's first granule).

**Pooled on granules** (``pool=k``): the layer's output is constant on each granule, so a
``k × k`` max-pooling (stride ``k``, as :class:`torch.nn.MaxPool2d`) of it takes, in each
window, the largest response of the granules that own a cell there. The layer then gives that
pooled map directly — each (window, granule) pair once — instead of writing every response over
its granule's cells and pooling those: the same numbers (a test pins it), without the
full-resolution map. Since a max commutes with a ReLU, ``conv → ReLU → pool`` is ``pool → ReLU``.
"""

from __future__ import annotations

import numpy as np

from granvid.errors import ParameterError
from granvid.granules import Granulation
from granvid.recognize import require_torch

torch = require_torch()
nn = torch.nn
F = torch.nn.functional

__all__ = ["GranulatedConv2d", "granule_cells"]

_PAD_MODES = {"zeros": "constant", "reflect": "reflect", "replicate": "replicate",
              "circular": "circular"}  # fmt: skip


def granule_cells(
    granules: Granulation | np.ndarray, out_hw: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Which granule each output cell takes and where each such granule is evaluated.

    ``granules`` is a :class:`~granvid.granules.Granulation` of the input frame or its
    ``H × W`` label array (representatives: each label's first pixel in raster order). Returns
    ``cells`` (``H′ × W′`` int64, ``0..m−1``: the granules that own a cell, renumbered in
    label order) and ``anchors`` (``m × 2``, row and column of each one's representative
    pixel, clamped into ``0..H′−1`` × ``0..W′−1``).

    >>> lab = np.array([[0, 0, 1], [2, 2, 1]])
    >>> cells, anchors = granule_cells(lab, (2, 3))
    >>> cells.tolist(), anchors.tolist()
    ([[0, 0, 1], [2, 2, 1]], [[0, 0], [0, 2], [1, 0]])
    """
    if isinstance(granules, Granulation):
        lab = np.asarray(granules.labels)
        seeds = np.asarray(granules.seeds, np.int64)
    else:
        lab = np.asarray(granules)
        seeds = None
    if lab.ndim != 2:
        raise ParameterError(f"granule labels must be H×W, got shape {lab.shape}")
    if lab.size == 0 or lab.min() < 0:
        raise ParameterError("granule labels must be non-negative, one per pixel")
    H, W = lab.shape
    Ho, Wo = out_hw
    if (Ho, Wo) == (H, W):  # "same" padding: a cell per pixel
        cell_lab = lab.astype(np.int64)
    else:
        rows = np.minimum(np.arange(Ho), H - 1)
        cols = np.minimum(np.arange(Wo), W - 1)
        cell_lab = lab[np.ix_(rows, cols)].astype(np.int64)
    n = int(lab.max()) + 1
    if seeds is None:
        present, first = np.unique(lab.ravel(), return_index=True)
        seeds = np.zeros(n, np.int64)
        seeds[present] = first
    elif seeds.size < n:
        raise ParameterError(f"{n} granule labels but {seeds.size} seeds")
    used = np.bincount(cell_lab.ravel(), minlength=n) > 0
    ids = np.flatnonzero(used)
    sy, sx = np.divmod(seeds[ids], W)
    anchors = np.stack([np.minimum(sy, Ho - 1), np.minimum(sx, Wo - 1)], axis=1)
    if ids.size == n:  # every granule owns a cell: its label is its number
        return cell_lab, anchors
    return (np.cumsum(used) - 1)[cell_lab], anchors


class GranulatedConv2d(nn.Module):
    """A wrapped :class:`torch.nn.Conv2d` evaluated once per granule (SPEC §6.2, module
    docstring): ``layer(x, granules)`` for ``x`` of shape ``N × C × H × W`` and one
    granulation per image (a sequence, or one for all), giving the wrapped layer's output
    shape. :attr:`evaluations` counts the kernel evaluations made (granules × filters, summed
    over calls); :meth:`reset` sets it to 0. Stride 1 and one group only: the granulation is the
    stride."""

    def __init__(self, conv: nn.Conv2d) -> None:
        super().__init__()
        if not isinstance(conv, nn.Conv2d):
            raise ParameterError(f"GranulatedConv2d wraps an nn.Conv2d, got {type(conv).__name__}")
        if tuple(conv.stride) != (1, 1):
            raise ParameterError(f"a granulated convolution has stride 1, got {conv.stride}")
        if conv.groups != 1:
            raise ParameterError(f"a granulated convolution has one group, got {conv.groups}")
        if isinstance(conv.padding, str):
            raise ParameterError("give the wrapped convolution's padding in pixels")
        self.conv = conv
        self.evaluations = 0

    def reset(self) -> None:
        self.evaluations = 0

    def output_size(self, H: int, W: int) -> tuple[int, int]:
        (kh, kw), (dh, dw), (ph, pw) = self.conv.kernel_size, self.conv.dilation, self.conv.padding
        return H + 2 * ph - dh * (kh - 1), W + 2 * pw - dw * (kw - 1)

    def forward(self, x, granules, pool: int = 0):  # noqa: ANN001 - torch tensors
        """The granulated layer's output for ``x`` and its granulations; with ``pool`` ``k``
        (> 1) its ``k × k`` max-pooled map (module docstring), ``N × F × H′//k × W′//k``."""
        if x.ndim != 4 or x.shape[1] != self.conv.in_channels:
            raise ParameterError(f"need N×{self.conv.in_channels}×H×W input, got {tuple(x.shape)}")
        N, C, H, W = x.shape
        per_image = [granules] * N if isinstance(granules, (Granulation, np.ndarray)) else list(
            granules)  # fmt: skip
        if len(per_image) != N:
            raise ParameterError(f"{N} images but {len(per_image)} granulations")
        Ho, Wo = self.output_size(H, W)
        if Ho < 1 or Wo < 1:
            raise ParameterError(f"a {H}×{W} input is smaller than the kernel")
        conv = self.conv
        (kh, kw), (dh, dw), (ph, pw) = conv.kernel_size, conv.dilation, conv.padding
        if ph or pw:
            mode = _PAD_MODES[conv.padding_mode]
            x = F.pad(x, (pw, pw, ph, ph), mode=mode) if mode != "constant" else F.pad(
                x, (pw, pw, ph, ph))  # fmt: skip
        Hp, Wp = x.shape[2], x.shape[3]
        offsets = (np.arange(kh)[:, None] * dh * Wp + np.arange(kw)[None, :] * dw).ravel()
        # the whole batch at once: anchors index the images' padded planes laid end to end,
        # cells index the batch's granules laid end to end
        idx, cell_idx, m = [], [], 0
        k = int(pool)
        if k > 1 and (Ho < k or Wo < k):
            raise ParameterError(f"a {Ho}×{Wo} output is smaller than the {k}×{k} pooling")
        for b, g in enumerate(per_image):
            labels = g.labels if isinstance(g, Granulation) else np.asarray(g)
            if labels.shape != (H, W):
                raise ParameterError(f"granulation {labels.shape} does not match the {H}×{W} input")
            cells, anchors = granule_cells(g, (Ho, Wo))
            idx.append(b * Hp * Wp + (anchors[:, :1] * Wp + anchors[:, 1:]) + offsets[None, :])
            if k > 1:
                cells = _windows(cells, k)
            cell_idx.append(cells.ravel() + m)
            m += len(anchors)
        planes = x.permute(1, 0, 2, 3).reshape(C, -1)  # C × (N·Hp·Wp)
        patches = planes[:, torch.from_numpy(np.concatenate(idx))]  # C × m × kh·kw
        patches = patches.permute(1, 0, 2).reshape(m, -1)  # channel-major, as the weight
        weight = conv.weight.reshape(conv.out_channels, -1)
        resp = F.linear(patches, weight, conv.bias)  # m × filters: the evaluations
        self.evaluations += resp.shape[0] * resp.shape[1]
        if k > 1:
            return _pooled(resp, np.concatenate(cell_idx), k, N, Ho // k, Wo // k)
        # each filter's responses written over its granules' cells
        out = resp.t().contiguous().index_select(1, torch.from_numpy(np.concatenate(cell_idx)))
        return out.reshape(-1, N, Ho, Wo).permute(1, 0, 2, 3).contiguous()


def _windows(cells: np.ndarray, k: int) -> np.ndarray:
    """The cells' granules by ``k × k`` pooling window: ``(Ho//k · Wo//k) × k²`` (rows and
    columns beyond the last whole window dropped, as max-pooling's floor mode does)."""
    ho, wo = cells.shape[0] // k, cells.shape[1] // k
    win = cells[: ho * k, : wo * k].reshape(ho, k, wo, k).transpose(0, 2, 1, 3)
    return win.reshape(ho * wo, k * k)


def _pooled(resp, windows: np.ndarray, k: int, N: int, ho: int, wo: int):  # noqa: ANN001, ANN202
    """Each window's largest response over the distinct granules it holds (``windows``:
    ``N·ho·wo·k²`` granule numbers, window-major) as ``N × F × ho × wo``."""
    nwin = N * ho * wo
    win = np.repeat(np.arange(nwin, dtype=np.int64), k * k)
    m = resp.shape[0]
    pairs = np.unique(win * m + windows)  # each (window, granule) once
    w_of, g_of = np.divmod(pairs, m)
    vals = resp.index_select(0, torch.from_numpy(g_of))  # pairs × filters
    if len(pairs) == nwin:  # every window holds one granule: its response is the maximum
        out = vals
    else:
        seg = torch.from_numpy(w_of).unsqueeze(1).expand(-1, resp.shape[1])
        out = torch.full((nwin, resp.shape[1]), -torch.inf, dtype=resp.dtype)
        out = out.scatter_reduce(0, seg, vals, reduce="amax", include_self=False)
    return out.reshape(N, ho, wo, -1).permute(0, 3, 1, 2).contiguous()
