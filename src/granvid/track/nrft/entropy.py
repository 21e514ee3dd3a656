"""Step 6: the intuitionistic entropy that resolves ambiguous granules (Eq. 4.14–4.22,
SPEC §4.6)."""

from __future__ import annotations

import math

import numpy as np

from granvid.types import Box

__all__ = ["intuitionistic_entropy", "granule_entropies"]

E = math.e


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


def _overlapping_ro(
    inside: np.ndarray,
    size: np.ndarray,
    csr: tuple[np.ndarray, np.ndarray] | None,
    gids: np.ndarray | None,
) -> np.ndarray:
    """``RO = 1 − ‖O_m − ℵ‖ / ‖O_m‖`` per region granule with the overlapping cardinality."""
    from granvid.errors import ParameterError
    from granvid.rough.cardinality import overlapping_cardinality

    if csr is None or gids is None:
        raise ParameterError("the overlapping cardinality needs the granules' membership")
    indptr, pixels = csr
    whole = np.flatnonzero(inside >= size)  # the lower approximation first ...
    part = np.flatnonzero((inside > 0) & (inside < size))  # ... then the boundary
    model = np.concatenate([whole, part])
    ro = np.zeros(size.size)
    if not model.size:
        return ro
    n_pixels = int(pixels.max()) + 1 if pixels.size else 0
    for g in model:
        rest = model[model != g]
        with_g = np.concatenate([gids[rest], gids[[g]]])  # the granule itself counted last
        full = overlapping_cardinality(indptr, pixels, with_g, n_pixels=n_pixels)
        without = overlapping_cardinality(indptr, pixels, gids[rest], n_pixels=n_pixels)
        ro[g] = 1.0 - without / full if full > 0 else 0.0
    return ro


def granule_entropies(
    mask: np.ndarray | None,
    models: list[np.ndarray],
    ri: np.ndarray,
    inv: np.ndarray,
    size: np.ndarray,
    W: int,
    pred: Box,
    shift: np.ndarray,
    nm: int,
    complement: str = "recompute",
    *,
    cardinality: str = "pixels",
    csr: tuple[np.ndarray, np.ndarray] | None = None,
    gids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``EI_O`` and ``EI_B`` of a track for every granule of a region at once (Eq. 4.14–4.22).

    ``mask``: the track's object model ``O_m`` (its pixel count ``nm``), ``models`` its last
    ``P`` models; ``ri`` the region's flat pixel indices, ``inv`` each pixel's granule
    (0..G−1), ``size`` the granules' pixel counts in the region; ``pred`` the predicted box and
    ``shift`` the predicted corner shifts (4 × 2) of the track; ``W`` the frame's width.
    ``RO = 1 − ‖O_m − ℵ‖/‖O_m‖``, ``NPO = P'/P`` (share of the models holding most of the
    granule), ``NPR = NPO·|l̃ ∩ L̃|/|l̃|``; ``complement="recompute"`` computes ``EI_B`` from
    ``1 − RO`` and ``(1 − NPO)(1 − |l̃ ∩ L̃|/|l̃|)``, ``"one-minus"`` takes ``1 − EI_O``.

    ``cardinality`` says what ``‖·‖`` counts. ``"pixels"`` **[decision, the default]**: pixels,
    so ``RO`` is the share of the model's pixels that lie in the granule. ``"overlapping"``:
    the overlapping cardinality of Eq. 4.14/4.17 (:mod:`granvid.rough.cardinality`) over the
    model's granules — the region's granules that meet ``O_m``, those wholly inside it first
    (the lower approximation), the granule itself last — from ``csr`` (the frame granulation's
    membership) and ``gids`` (each region granule's id in it). With non-overlapping granules
    every granule counts 1, so ``RO = 1/|granules of O_m|`` for a granule of the model.
    """
    G = size.size
    inside = np.bincount(inv, mask.ravel()[ri], G) if mask is not None else np.zeros(G)
    if cardinality == "overlapping":
        ro = _overlapping_ro(inside, size, csr, gids)
    else:
        ro = 1.0 - (max(nm, 1) - inside) / max(nm, 1)  # RO = 1 − ‖O_m − ℵ‖/‖O_m‖
    npo = np.zeros(G)
    for m in models:  # P': the models holding most of the granule
        npo += np.bincount(inv, m.ravel()[ri], G) * 2 > size
    npo /= max(len(models), 1)
    ys, xs = np.divmod(ri, W)
    d = shift.mean(axis=0)
    xs2, ys2 = xs + d[0], ys + d[1]
    hit = (xs2 >= pred.x) & (xs2 < pred.x1) & (ys2 >= pred.y) & (ys2 < pred.y1)
    frac = np.bincount(inv, hit, G) / size  # |l̃ ∩ L̃| / |l̃|
    npr = npo * frac
    ei_o = intuitionistic_entropy(ro, npr)
    if complement == "one-minus":
        return ei_o, 1.0 - ei_o
    return ei_o, intuitionistic_entropy(1.0 - ro, (1.0 - npo) * (1.0 - frac))
