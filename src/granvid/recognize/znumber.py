"""Z-number scene description (SPEC §6.3, **[reconstruction]**: the book's Tables 6.5-6.12
are lost; the rule bases are data, :file:`zrules.json`, replaceable by the user's own).

A Z-number ``Z = (A, B)`` (Zadeh 2011) restricts a variable, here an object's category or the
scene, to ``A``, and states in ``B`` how reliable that restriction is, as a certainty term.

* **Categories** (Tables 6.5-6.9): each category lists the labels it holds (transport ← car,
  bus, truck, train, boat; two wheeler ← bicycle, motorbike; …). A frame's membership in a
  category is the largest score of its members (fuzzy OR, ``max``).
* **Certainty terms**: a score ``s`` is *very likely* (``s ≥ 0.9``), *likely* (≥ 0.75),
  *somewhat likely* (≥ 0.5), else *unlikely* (the file's ``certainty`` list, thresholds
  descending).
* **Scenes** (Table 6.11): rules over category memberships with AND = ``min``, OR = ``max``,
  NOT = ``1 − μ``; the scene is the rule of largest membership, and the default scene
  (*outdoor*) when none reaches the lowest term above *unlikely*, with certainty
  ``1 −`` the best rule's membership.
* **Windows**: over a window of frames a category's score is its mean score where present
  times the fraction of frames it is present in.
* **Sentences** (Tables 6.10, 6.12): "a vehicle is very likely moving on a street" (a
  scene's ``phrase``; "in the SCENE" when the file gives none).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from granvid.errors import FormatError, ParameterError, SourceError

__all__ = ["ZRules", "ZNumber", "Region", "describe_frame", "window_scores"]


@dataclass(frozen=True)
class ZNumber:
    """``(A, B)``: the restriction ``value`` with reliability ``term`` (from ``score``)."""

    value: str
    term: str
    score: float

    def __str__(self) -> str:
        return f"({self.value}, {self.term})"


@dataclass(frozen=True)
class Region:
    """A recognized region of a frame: its ``label`` with classifier ``score`` and whether it
    is ``moving`` or static."""

    label: str
    score: float
    moving: bool = True


class ZRules:
    """The category and scene rule bases and the certainty terms (module docstring)."""

    def __init__(self, doc: Mapping[str, Any], source: str = "rules") -> None:
        try:
            terms = [(float(t), str(name)) for t, name in doc["certainty"]]
            cats = {
                str(c): (str(v.get("noun", c)), tuple(str(x) for x in v["labels"]))
                for c, v in doc["categories"].items()
            }
            scenes = [(str(s["scene"]), str(s.get("phrase", f"in the {s['scene']}")), s["rule"])
                      for s in doc["scenes"]]  # fmt: skip
            d = doc.get("default_scene", {"scene": "outdoor", "phrase": "outdoors"})
            default = (str(d["scene"]), str(d.get("phrase", f"in the {d['scene']}")))
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise FormatError(
                f"{source}: not a Z-number rule file ({type(e).__name__}: {e})"
            ) from None
        if not terms or [t for t, _ in terms] != sorted((t for t, _ in terms), reverse=True):
            raise FormatError(f"{source}: certainty thresholds must be given in descending order")
        self.terms, self.categories, self.scenes, self.default = terms, cats, scenes, default
        for name, _, rule in scenes:
            self._check(rule, f"{source}: scene {name!r}")

    @classmethod
    def load(cls, path: str | Path | None = None) -> ZRules:
        """The rule file at ``path``, or the one shipped with granvid."""
        if path is None:
            text = resources.files("granvid.recognize").joinpath("zrules.json").read_text("utf-8")
            return cls(json.loads(text), "zrules.json")
        p = Path(path)
        if not p.is_file():
            raise SourceError(f"{p}: no such rule file")
        try:
            doc = json.loads(p.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise FormatError(f"{p}: not JSON ({e})") from None
        return cls(doc, str(p))

    def _check(self, rule: Any, where: str) -> None:
        if isinstance(rule, str):
            if rule not in self.categories:
                raise FormatError(f"{where} names the unknown category {rule!r}")
            return
        if not isinstance(rule, Mapping) or len(rule) != 1:
            raise FormatError(f"{where}: a rule is a category or one of and / or / not")
        (op, arg), = rule.items()  # fmt: skip
        if op == "not":
            self._check(arg, where)
        elif op in ("and", "or") and isinstance(arg, list) and arg:
            for r in arg:
                self._check(r, where)
        else:
            raise FormatError(f"{where}: unknown operator {op!r} (and / or / not)")

    # -- the fuzzy machinery ----------------------------------------------------------------------
    def term(self, score: float) -> str:
        """The certainty term of a score in ``[0, 1]``."""
        if not 0.0 <= score <= 1.0:
            raise ParameterError(f"a score must lie in [0, 1], got {score}")
        return next(name for t, name in self.terms if score >= t)

    def memberships(self, scores: Mapping[str, float]) -> dict[str, float]:
        """Each category's membership from label scores (fuzzy OR over its labels)."""
        return {c: max((float(scores.get(x, 0.0)) for x in labels), default=0.0)
                for c, (_, labels) in self.categories.items()}  # fmt: skip

    def category_of(self, label: str) -> str | None:
        """The first category (file order) that holds ``label``."""
        return next((c for c, (_, labels) in self.categories.items() if label in labels), None)

    def _eval(self, rule: Any, mu: Mapping[str, float]) -> float:
        if isinstance(rule, str):
            return mu[rule]
        (op, arg), = rule.items()  # fmt: skip
        if op == "not":
            return 1.0 - self._eval(arg, mu)
        vals = [self._eval(r, mu) for r in arg]
        return min(vals) if op == "and" else max(vals)

    def scene(self, mu: Mapping[str, float]) -> tuple[ZNumber, str]:
        """The scene's Z-number and its phrase from category memberships (module docstring)."""
        best = max(((self._eval(rule, mu), name, phrase) for name, phrase, rule in self.scenes),
                   key=lambda v: v[0], default=(0.0, *self.default))  # fmt: skip
        floor = self.terms[-2][0] if len(self.terms) > 1 else 0.0
        if best[0] < floor:
            s = 1.0 - best[0]
            return ZNumber(self.default[0], self.term(s), s), self.default[1]
        return ZNumber(best[1], self.term(best[0]), best[0]), best[2]


def describe_frame(regions: Sequence[Region], rules: ZRules | None = None) -> dict:
    """One frame's description: per region its Z-number ``(category, certainty)``, the scene's
    Z-number and one sentence per region of a known category ("a vehicle is very likely moving
    on a street").

    >>> d = describe_frame([Region("car", 0.95), Region("chair", 0.3, moving=False)])
    >>> str(d["scene"]), d["sentences"][0]
    ('(street, very likely)', 'a vehicle is very likely moving on a street')
    """
    rules = rules or ZRules.load()
    best: dict[str, float] = {}
    for r in regions:
        best[r.label] = max(best.get(r.label, 0.0), float(r.score))
    z_scene, phrase = rules.scene(rules.memberships(best))
    out, sentences = [], []
    for r in regions:
        cat = rules.category_of(r.label)
        z = None if cat is None else ZNumber(cat, rules.term(float(r.score)), float(r.score))
        out.append({"label": r.label, "moving": r.moving, "z": z})
        if z is not None:
            noun = rules.categories[cat][0]
            state = "moving" if r.moving else "standing"
            article = "an" if noun[0] in "aeiou" else "a"
            sentences.append(f"{article} {noun} is {z.term} {state} {phrase}")
    return {"regions": out, "scene": z_scene, "sentences": sentences}


def window_scores(frames: Iterable[Mapping[str, float]], rules: ZRules | None = None) -> dict:
    """Windowed Z-numbers of the categories over frames of label scores: a category's score is
    its mean membership over the frames where it is present (membership > 0) times the share
    of frames it is present in; returns ``{category: ZNumber}`` for those present at all."""
    rules = rules or ZRules.load()
    per = [rules.memberships(f) for f in frames]
    if not per:
        raise ParameterError("a window needs at least one frame")
    out = {}
    for c in rules.categories:
        present = [m[c] for m in per if m[c] > 0]
        if present:
            s = sum(present) / len(per)  # mean where present × share of frames present
            out[c] = ZNumber(c, rules.term(s), s)
    return out
