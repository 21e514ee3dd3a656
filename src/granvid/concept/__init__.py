"""Video conceptualization (book ch. 7): motion entropy, moving-pattern classes, probable events
and highlight frames, streaming."""

from granvid.concept.conceptualizer import (
    OBJECT,
    SUDDEN_CHANGE,
    ConceptConfig,
    Conceptualizer,
    FrameConcept,
)
from granvid.concept.entropy import (
    CONT_MOV,
    RND_MOV,
    SUDD_CHNG,
    RoughMembership,
    decide,
    membership,
    motion_entropy,
    reversal,
    signs_agree,
)

__all__ = [
    "Conceptualizer",
    "ConceptConfig",
    "FrameConcept",
    "SUDDEN_CHANGE",
    "OBJECT",
    "CONT_MOV",
    "RND_MOV",
    "SUDD_CHNG",
    "RoughMembership",
    "membership",
    "motion_entropy",
    "decide",
    "signs_agree",
    "reversal",
]
