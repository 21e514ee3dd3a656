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
) -> tuple[np.ndarray, np.ndarray]:
    """``EI_O`` and ``EI_B`` of a track for every granule of a region at once (Eq. 4.14–4.22).

    ``mask``: the track's object model ``O_m`` (its pixel count ``nm``), ``models`` its last
    ``P`` models; ``ri`` the region's flat pixel indices, ``inv`` each pixel's granule
    (0..G−1), ``size`` the granules' pixel counts in the region; ``pred`` the predicted box and
    ``shift`` the predicted corner shifts (4 × 2) of the track; ``W`` the frame's width.
    ``RO = 1 − ‖O_m − ℵ‖/‖O_m‖``, ``NPO = P'/P`` (share of the models holding most of the
    granule), ``NPR = NPO·|l̃ ∩ L̃|/|l̃|``; ``complement="recompute"`` computes ``EI_B`` from
    ``1 − RO`` and ``(1 − NPO)(1 − |l̃ ∩ L̃|/|l̃|)``, ``"one-minus"`` takes ``1 − EI_O``.
    """
    G = size.size
    inside = np.bincount(inv, mask.ravel()[ri], G) if mask is not None else np.zeros(G)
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
