import math

import numpy as np
import pytest

from granvid.concept import (
    CONT_MOV,
    RND_MOV,
    SUDD_CHNG,
    decide,
    membership,
    motion_entropy,
    reversal,
    signs_agree,
)
from granvid.concept.entropy import change_offset, continuous_but_one, static_transition
from granvid.errors import ParameterError


def _me(mr):
    return mr * math.exp(1 - mr)


def test_constant_velocity_has_zero_entropy():
    d = np.array([[0, 2]] * 5)
    me, parts = motion_entropy(d, rel_tol=0, sc_deadzone=0)
    assert me == 0 and parts["VR"] == 0 and parts["AR"] == 0


def test_literal_stop_by_hand():
    # Shift magnitudes 0 0 0 2 2 (mean 0.8): two large -> VR = 3/5; SC = 0 0 −2 0 (mean 0.5):
    # one large -> AR = 3/4 (Eqs. 7.7-7.9 with no tolerance)
    d = np.array([[0, 0], [0, 0], [0, 0], [0, 2], [0, 2]])
    me, p = motion_entropy(d, rel_tol=0, sc_deadzone=0)
    assert p["VR"] == pytest.approx(0.6) and p["AR"] == pytest.approx(0.75)
    assert me == pytest.approx(_me(0.675))
    assert me > 0.9


def test_tolerances_absorb_one_pixel_rounding():
    d = np.array([[0, 2], [0, 2], [0, 1], [0, 2], [0, 2]])
    literal, _ = motion_entropy(d, rel_tol=0, sc_deadzone=0)
    tolerant, _ = motion_entropy(d)
    assert literal > 0.6 and tolerant == 0.0
    # a real stop survives the tolerances
    stop = np.array([[0, 0], [0, 0], [0, 0], [0, 3], [0, 3]])
    assert motion_entropy(stop)[0] > 0.9


def test_me_is_increasing_in_mr_and_bounded():
    mr = np.linspace(0, 1, 101)
    me = mr * np.exp(1 - mr)
    assert np.all(np.diff(me) > 0) and me[-1] == pytest.approx(1.0)


def test_per_axis_mode_and_bad_input():
    d = np.array([[1, 2], [1, 2], [1, 2]])
    assert motion_entropy(d, mode="per-axis")[0] == 0
    with pytest.raises(ParameterError):
        motion_entropy(d, mode="nope")
    with pytest.raises(ParameterError):
        motion_entropy(np.array([[0, 1]]))


def test_signs_and_rough_memberships():
    assert signs_agree(np.array([0, 2]), np.array([-1, 3]))  # zero agrees with anything
    assert not signs_agree(np.array([1, 2]), np.array([-1, 3]))
    cont = membership(np.array([[0, 2], [1, 2], [0, 3]]))
    assert cont.lower_object and cont.upper_object and not cont.upper_background
    static = membership(np.zeros((4, 2), int))
    assert static.lower_background and static.upper_background and not static.upper_object
    stop = membership(np.array([[0, 0], [0, 2], [0, 2]]))
    assert stop.background_boundary and stop.object_boundary
    jitter = membership(np.array([[2, -1], [-2, 1], [2, -2]]))  # 1st and 3rd share a sign
    assert not jitter.lower_object and jitter.upper_object


def test_transitions_reversal_and_change_offset():
    assert static_transition(np.array([[0, 0], [0, 0], [0, 2], [0, 2]])) == "stop"
    assert static_transition(np.array([[0, 3], [0, 3], [0, 0], [0, 0]])) == "start"
    assert static_transition(np.array([[0, 3], [0, 0], [0, 3], [0, 0]])) is None  # scattered
    assert static_transition(np.array([[0, 0], [0, 0], [0, 0], [0, 2]])) is None  # one mover
    assert reversal(np.array([[0, -2], [0, -2], [0, 2], [0, 2], [0, 2]]))
    assert not reversal(np.array([[0, 2]] * 5))
    assert not reversal(np.array([[0, 2], [0, -2], [0, 2], [0, -2]]))  # alternating jitter
    # a car driving down (dy 2) whose box jumps sideways once: its lateral jitter is not the
    # axis of motion by the median |component| (by the sum it is, and its sign flip a turn)
    jump = np.array([[2, -1], [2, -2], [3, -7], [2, 1], [2, 1], [2, 2]])
    assert reversal(jump, run=3, axis="sum") and not reversal(jump, run=3)
    # a real reversal along the same axis is found by both readings
    back = np.array([[2, 0], [2, 1], [2, 0], [-2, 0], [-2, -1], [-2, 0]])
    assert reversal(back, run=3) and reversal(back, run=3, axis="sum")
    assert change_offset(np.array([[0, 0], [0, 0], [0, 0], [0, 2], [0, 2]])) == 3
    assert change_offset(np.array([[0, -2], [0, -2], [0, 2], [0, 2]])) == 2


def test_algorithm_6_decisions():
    cont = membership(np.array([[0, 2]] * 5))
    assert decide(cont, 0.8) == CONT_MOV  # in low(O_t) whatever ME
    stop = membership(np.array([[0, 0], [0, 0], [0, 0], [0, 2], [0, 2]]))
    assert decide(stop, 0.95) == SUDD_CHNG
    assert decide(stop, 0.95, consistent=False) == RND_MOV
    assert decide(stop, 0.5) == RND_MOV
    assert decide(stop, 0.1) == CONT_MOV
    turned = membership(np.array([[0, -2], [0, -2], [0, 2], [0, 2]]))
    assert decide(turned, 0.7) == RND_MOV  # Algorithm 6 alone misses a reversal
    assert decide(turned, 0.7, turned=True) == SUDD_CHNG
    moving = membership(np.array([[1, 2], [-1, 2], [2, -1]]))  # no zero shift
    assert decide(moving, 0.95) == RND_MOV
    assert decide(moving, 0.95, strict=False) == SUDD_CHNG


def test_continuous_but_one_position_left_out():
    """One box off for one frame spoils two displacements (there and back): leaving that one
    position out (its two shifts joined) gives ``low(O_t)``; so does leaving out the newest
    or the oldest. A stop, a reversal and a jitter stay out."""
    off = [[2, 1], [2, 1], [2, 6], [2, -4], [2, 1], [2, 1]]  # one box 5 px to the side
    assert not membership(off).lower_object and continuous_but_one(off)
    assert continuous_but_one([[2, 0]] * 6)
    assert continuous_but_one([[0, 0]] + [[2, 0]] * 5)  # the newest position left out
    assert continuous_but_one([[2, 0]] * 5 + [[-3, 0]])  # the oldest
    assert not continuous_but_one([[0, 0], [0, 0]] + [[2, 0]] * 4)  # a stop
    assert not continuous_but_one([[2, 0]] * 3 + [[-2, 0]] * 3)  # a reversal
    assert not continuous_but_one([[2, 0], [-2, 0]] * 3)  # going nowhere
    assert not continuous_but_one([[0, 0]] * 6)


def test_steady_moves_random_to_continuous_and_nothing_else():
    """``decide(steady=True)`` (``ConceptConfig.outlier_boxes``) turns ``RndMov`` into
    ``ContMov``; both sudden-change rules are tested before it."""
    off = membership([[2, 1], [2, 1], [2, 6], [2, -4], [2, 1], [2, 1]])
    assert decide(off, 0.6) == RND_MOV
    assert decide(off, 0.6, steady=True) == CONT_MOV
    stop = membership([[0, 0], [0, 0], [0, 0], [2, 0], [2, 0], [2, 0]])
    assert decide(stop, 0.95, steady=True) == SUDD_CHNG
    turn = membership([[-2, 0]] * 3 + [[2, 0]] * 3)
    assert decide(turn, 0.5, turned=True, steady=True) == SUDD_CHNG
