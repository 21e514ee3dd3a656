"""The recognizer of chapter 6: a small CNN whose first convolution is granulated
(:class:`~granvid.recognize.granulated.GranulatedConv2d`), trained here on CPU.

**[reconstruction]** (SPEC §6.2: "then max-pooling, ReLU, the remaining layers and a fully
connected classifier"), on ``32 × 32`` RGB crops, ``arch`` (**[switch]**):

* ``"small"`` (default): conv 3→16 (3×3, granulated) → ReLU → max-pool 2 → conv 16→32 → ReLU
  → max-pool 2 → conv 32→64 → ReLU → global average → linear to the four classes of
  :data:`~granvid.recognize.data.CLASSES`;
* ``"alexnet"``: the first layer of the network the book reuses (AlexNet, Krizhevsky et al.
  2012: 96 filters 11×11; stride 1 with "same" padding, as the granulation sets the stride,
  SPEC §6.2) → ReLU → max-pool 4 → conv 96→64 → ReLU → max-pool 2 → conv 64→64 → ReLU → global
  average → linear. Its first layer is where the network's work is, which is where the book's
  saving lies: granulated, it costs a fraction of the pixel-level network.

``aspect`` (**[switch]**, beyond SPEC §6.2; off by default): the classifier also takes the
box's shape, ``log(h / w)`` (:func:`~granvid.recognize.data.aspect`), beside the 64 pooled
features — every crop is resized to a square, so without it a walker's tall box and a car's
wide one reach the network with the same shape. Measured over seeds 0–2
(``docs/results/ch6.md``): OTB Crossing's walker, the only real person sequence held back, is
recognized in 0.34 of his crops on average against 0.17, overall held-back accuracy 0.933
against 0.925, but background recall 0.906 against 0.943 and, with seed 0 (the shipped
weights' seed), the walker in 0.17 of his crops against 0.27 — so the shipped network stays
image-only and ``granvid train --aspect`` trains the other.

``people`` (**[decision]**, beyond SPEC §6.2; on in the shipped network, ``granvid train
--no-people`` for the image-only one): OpenCV's pretrained HOG people detector's score of each
crop's box (:mod:`granvid.recognize.people`) is taken as independent evidence — the
network's probabilities times the score's likelihood under each class (a normal law per class
fitted on the training crops by :func:`train`), normalized. The network itself is the same;
held back, OTB Crossing's walker is recognized in 0.23 of his crops by the network alone and
in 0.53 with the evidence, and the held-back accuracy is 0.925 against 0.952
(``docs/results/ch6.md``).

Granulated, the first layer's max-pooling is taken on its granules
(:class:`~granvid.recognize.granulated.GranulatedConv2d`, ``pool``; the same numbers).
``granules`` picks the first layer's
granulation: ``"pixels"`` (ungranulated: the ordinary convolution, the book's pixel-level
baseline), ``"windows"`` (equal 3×3), ``"quadtree"`` or ``"spatio-color"`` (Eq. 3.1, ``Thr``
30). Training is seeded and deterministic on one thread: Adam, cross-entropy weighted by the
inverse class frequency (the classes are unbalanced); the crops' augmentation (moved, rescaled,
mirrored boxes) is :mod:`~granvid.recognize.data`'s.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from granvid.errors import FormatError, ParameterError, SourceError, check_choice
from granvid.granules import Granulation, Quadtree, SpatioColor, windows
from granvid.recognize import require_torch
from granvid.recognize.data import CLASSES, Crops
from granvid.recognize.granulated import GranulatedConv2d
from granvid.recognize.people import PeopleEvidence

torch = require_torch()
nn = torch.nn

__all__ = [
    "ARCHS",
    "GRANULES",
    "SHIPPED",
    "GrNet",
    "train",
    "evaluate",
    "save_weights",
    "load_weights",
    "shipped_model",
]

GRANULES = ("pixels", "windows", "quadtree", "spatio-color")
ARCHS = ("small", "alexnet")
_FORMAT = "granvid-grnet-1"
#: the weights shipped with the package (98 KB): ``make weights`` regenerates them, which runs
#: ``granvid train --data ../shared/data`` with its defaults (spatio-color, 12 epochs, seed 0)
SHIPPED = Path(__file__).with_name("grnet.pt")


class GrNet(nn.Module):
    """The recognizer (module docstring). ``model(x, granulations, aspect)``: logits of ``x``
    (``N × 3 × 32 × 32`` float, :meth:`tensor`) whose boxes have ``aspect`` (``N`` floats,
    :func:`~granvid.recognize.data.aspect`; read only with ``aspect=True``); :meth:`predict`
    takes uint8 crops. ``people``: the HOG people evidence (module docstring), a
    :class:`~granvid.recognize.people.PeopleEvidence` fitted by :func:`train` (``None``: the
    network alone)."""

    def __init__(
        self,
        granules: str = "spatio-color",
        thr: float = 30.0,
        seed: int = 0,
        arch: str = "small",
        aspect: bool = False,
        people: bool = False,
    ) -> None:
        super().__init__()
        check_choice("granules", granules, GRANULES)
        check_choice("arch", arch, ARCHS)
        self.granules, self.thr, self.arch, self.aspect = granules, float(thr), arch, bool(aspect)
        self.people = PeopleEvidence() if people else None
        with torch.random.fork_rng():  # the initial weights are the seed's, global state kept
            torch.manual_seed(seed)
            self._build()

    def _build(self) -> None:
        if self.arch == "small":
            self.first, self.pool = GranulatedConv2d(nn.Conv2d(3, 16, 3, padding=1)), 2
            rest = (nn.Conv2d(16, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                    nn.Conv2d(32, 64, 3, padding=1), nn.ReLU())  # fmt: skip
        else:
            self.first, self.pool = GranulatedConv2d(nn.Conv2d(3, 96, 11, padding=5)), 4
            rest = (nn.Conv2d(96, 64, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
                    nn.Conv2d(64, 64, 3, padding=1), nn.ReLU())  # fmt: skip
        self.body = nn.Sequential(
            nn.ReLU(), nn.MaxPool2d(self.pool), *rest, nn.AdaptiveAvgPool2d(1), nn.Flatten(),
        )  # fmt: skip
        self.head = nn.Linear(64 + self.aspect, len(CLASSES))

    @staticmethod
    def tensor(crops: np.ndarray):  # noqa: ANN205 - a torch tensor
        """uint8 ``N × S × S × 3`` crops → the network's float input."""
        return torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).float() / 255 - 0.5

    def granulate(self, crops: np.ndarray) -> list[Granulation] | None:
        """The first layer's granulation of each crop (``None`` at pixel level)."""
        if self.granules == "pixels":
            return None
        if self.granules == "spatio-color":
            sc = SpatioColor(self.thr)
            return [sc(c) for c in crops]
        if self.granules == "windows":
            return [windows(crops.shape[1:3], 3)] * len(crops)
        qt = Quadtree()
        return [qt(c.mean(axis=2)) for c in crops]

    def forward(  # noqa: ANN201 - a torch tensor
        self,
        x,
        granulations: list[Granulation] | None = None,
        aspect=None,  # noqa: ANN001
    ):
        if granulations is None:
            h = self.body(self.first.conv(x))
        else:
            # the first layer max-pooled on its granules, then its ReLU (they commute):
            # body[2:] is what follows the ReLU and the pooling of the pixel-level path
            h = self.body[2:](torch.relu(self.first(x, granulations, pool=self.pool)))
        if self.aspect:
            if aspect is None:
                raise ParameterError("this network also takes each crop's box aspect")
            a = torch.as_tensor(np.asarray(aspect, np.float32)).reshape(-1, 1)
            h = torch.cat([h, a], dim=1)
        return self.head(h)

    def probabilities(
        self,
        crops: np.ndarray,
        aspects: np.ndarray | None = None,
        people: np.ndarray | None = None,
        *,
        batch: int = 256,
    ) -> np.ndarray:
        """Class probabilities (``N × len(CLASSES)``) of uint8 crops whose boxes have
        ``aspects`` (``N`` floats, :func:`~granvid.recognize.data.aspect`; needed when the
        network takes them) and HOG ``people`` scores
        (:func:`~granvid.recognize.people.people_score`; needed when the network weighs them):
        the softmax, times the people evidence's likelihoods when there is one."""
        if self.aspect and (aspects is None or len(aspects) != len(crops)):
            raise ParameterError("this network also takes each crop's box aspect: give aspects")
        if self.people is not None:
            if not self.people.fitted:
                raise ParameterError("this network's people evidence is not fitted: train it")
            if people is None or len(people) != len(crops):
                raise ParameterError(
                    "this network also weighs each crop's HOG people score: give people "
                    "(granvid.recognize.people.people_scores)"
                )
        self.eval()
        out = [np.zeros((0, len(CLASSES)), np.float32)]
        with torch.no_grad():
            for i in range(0, len(crops), batch):
                c = crops[i : i + batch]
                a = None if aspects is None else aspects[i : i + batch]
                out.append(torch.softmax(self(self.tensor(c), self.granulate(c), a), dim=1).numpy())
        p = np.concatenate(out)
        return p if self.people is None else self.people.fuse(p, people)

    def predict(
        self,
        crops: np.ndarray,
        aspects: np.ndarray | None = None,
        people: np.ndarray | None = None,
        *,
        batch: int = 256,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Class index and probability of each uint8 crop (``aspects``, ``people`` as
        :meth:`probabilities`)."""
        p = self.probabilities(crops, aspects, people, batch=batch)
        return p.argmax(axis=1), p.max(axis=1, initial=0.0)


def train(
    model: GrNet,
    crops: Crops,
    *,
    epochs: int = 10,
    lr: float = 3e-3,
    batch: int = 64,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
    on_epoch: Callable[[int], None] | None = None,
) -> list[float]:
    """Train ``model`` on ``crops`` (module docstring); returns each epoch's mean loss.
    ``on_epoch(k)`` is called after the k-th epoch (``granvid train`` saves the weights there,
    so an interrupted run keeps its last whole epoch). A people evidence not yet fitted is
    fitted on ``crops`` (``granvid train`` fits it on all its training crops first, so that a
    fine-tuning's second set does not replace the first's)."""
    if epochs < 0 or batch < 1 or not lr > 0:
        raise ParameterError("need epochs >= 0, batch >= 1 and lr > 0")
    if not len(crops):
        raise ParameterError("no crops to train on")
    if model.people is not None and not model.people.fitted:  # from the training crops
        model.people.fit(crops.people, crops.y, len(CLASSES))
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    x, y = model.tensor(crops.x), torch.from_numpy(crops.y)
    asp = crops.aspect
    grans = model.granulate(crops.x)
    counts = np.bincount(crops.y, minlength=len(CLASSES)).astype(float)
    w = np.where(counts > 0, counts.sum() / np.maximum(counts, 1) / (counts > 0).sum(), 0.0)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(w, dtype=torch.float32))
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    losses = []
    for ep in range(epochs):
        model.train()
        t0, tot = time.perf_counter(), 0.0
        order = rng.permutation(len(y))
        for i in range(0, len(order), batch):
            idx = order[i : i + batch]
            g = None if grans is None else [grans[j] for j in idx]
            opt.zero_grad()
            loss = loss_fn(model(x[idx], g, asp[idx]), y[idx])
            loss.backward()
            opt.step()
            tot += float(loss.detach()) * len(idx)
        losses.append(tot / len(order))
        if log:
            log(
                f"epoch {ep + 1}/{epochs}: loss {losses[-1]:.4f} ({time.perf_counter() - t0:.1f} s)"
            )
        if on_epoch:
            on_epoch(ep + 1)
    return losses


def evaluate(model: GrNet, crops: Crops) -> dict:
    """Accuracy, each class's recall (``None`` when the class is absent) and the confusion
    matrix (rows: truth, columns: predicted) on ``crops``; ``ms_per_crop`` of inference."""
    t0 = time.perf_counter()
    pred, _ = model.predict(crops.x, crops.aspect, crops.people)
    ms = 1000 * (time.perf_counter() - t0) / max(len(crops), 1)
    k = len(CLASSES)
    conf = np.bincount(crops.y * k + pred, minlength=k * k).reshape(k, k)
    recall = {c: (float(conf[i, i] / conf[i].sum()) if conf[i].sum() else None)
              for i, c in enumerate(CLASSES)}  # fmt: skip
    acc = float(np.trace(conf) / conf.sum()) if conf.sum() else float("nan")
    return {"accuracy": acc, "recall": recall, "confusion": conf.tolist(), "crops": len(crops),
            "ms_per_crop": ms}  # fmt: skip


def save_weights(model: GrNet, path: str | Path) -> Path:
    """Write the weights file (atomically: an interrupt never leaves half a file)."""
    import os

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".part")
    doc = {
        "format": _FORMAT,
        "granules": model.granules,
        "thr": model.thr,
        "arch": model.arch,
        "aspect": model.aspect,
        "classes": list(CLASSES),
        "state": model.state_dict(),
    }
    if model.people is not None and model.people.fitted:
        doc["people"] = model.people.as_dict()
    torch.save(doc, tmp)
    os.replace(tmp, p)
    return p


def load_weights(path: str | Path, granules: str | None = None) -> GrNet:
    """A network from a weights file of :func:`save_weights`; ``granules`` overrides the
    file's first-layer granulation (the weights are the same layer's)."""
    p = Path(path)
    if not p.is_file():
        raise SourceError(f"{p}: no such weights file")
    try:
        doc = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many kinds on a corrupt file
        raise FormatError(f"{p}: not a granvid weights file ({type(e).__name__})") from None
    if not isinstance(doc, dict) or doc.get("format") != _FORMAT:
        raise FormatError(f"{p}: not a granvid weights file (format {_FORMAT} expected)")
    if list(doc.get("classes", [])) != list(CLASSES):
        raise FormatError(f"{p}: trained for classes {doc.get('classes')}, not {list(CLASSES)}")
    arch = doc.get("arch", "small")  # files written before the switch are the small network
    if arch not in ARCHS:
        raise FormatError(f"{p}: unknown network {arch!r} (known: {', '.join(ARCHS)})")
    aspect = bool(doc.get("aspect", False))  # files written before the switch: image only
    model = GrNet(granules or doc["granules"], doc.get("thr", 30.0), arch=arch, aspect=aspect)
    if "people" in doc:  # files written before the people evidence: the network alone
        try:
            model.people = PeopleEvidence(doc["people"]["mean"], doc["people"]["sd"])
        except (KeyError, TypeError, ValueError, ParameterError) as e:
            raise FormatError(f"{p}: its people evidence is unreadable ({e})") from None
        if model.people.mean.shape != (len(CLASSES),):
            raise FormatError(f"{p}: its people evidence is not one law per class")
    state = dict(doc["state"])
    last = f"body.{len(model.body)}."  # there, before the switch, the classifier's layer
    state = {("head." + k[len(last) :] if k.startswith(last) else k): v for k, v in state.items()}
    try:
        model.load_state_dict(state)
    except (RuntimeError, KeyError) as e:
        raise FormatError(
            f"{p}: weights do not fit the network ({str(e).splitlines()[0]})"
        ) from None
    return model


def shipped_model() -> GrNet:
    """The recognizer of the shipped weights (:data:`SHIPPED`)."""
    if not SHIPPED.is_file():
        raise SourceError(f"{SHIPPED}: the shipped weights are missing; run make weights")
    return load_weights(SHIPPED)
