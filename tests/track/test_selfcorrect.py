import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.track import RESpTmpTracker, SelfCorrecting
from granvid.types import Box, Frame


def _frames(n=40):
    # the first n frames of the 150-frame scene: a walker RE-SpTmp can follow (a scene made
    # n frames long crosses the frame in n frames, faster than step 4's search box grows)
    s = make_scene("single", frames=150, seed=0)
    first = next(r for r in s.records[0] if r["id"] == 1)["visible"]
    return [Frame(t, t / 15, s.render(t)[0]) for t in range(n)], Box(*first)


def _run(tracker, frames, box):
    out = [tracker.init(frames[0], box)]
    out += [tracker.update(f) for f in frames[1:]]
    return out


def test_never_flagged_equals_the_plain_tracker():
    frames, box = _frames()
    plain = _run(RESpTmpTracker(), frames, box)
    wrapped = SelfCorrecting(RESpTmpTracker(), b_max=1.0)
    corr = _run(wrapped, frames, box)
    assert wrapped.corrections == 0
    for a, b in zip(plain, corr):
        np.testing.assert_array_equal(a.box.as_array(), b.box.as_array())


def test_flagged_frames_keep_the_lowest_b():
    frames, box = _frames(20)
    wrapped = SelfCorrecting(RESpTmpTracker(), b_max=0.0)  # every frame is re-tracked
    tracks = _run(wrapped, frames, box)[1:]
    assert wrapped.corrections == sum(t.diagnostics["b_first"] > 0 for t in tracks) > 0
    for t in tracks:
        d = t.diagnostics
        assert d["b"] <= d["b_first"]
        assert d["corrected"] == (d["b"] < d["b_first"])
    assert wrapped.improved == sum(t.diagnostics["corrected"] for t in tracks)
    assert wrapped.tracker.config == RESpTmpTracker().config  # base config restored


def test_bad_parameters():
    with pytest.raises(ParameterError):
        SelfCorrecting(RESpTmpTracker(), b_max=2)
    with pytest.raises(ParameterError):
        SelfCorrecting(RESpTmpTracker(), alternatives=[{"no_such_field": 1}])
    with pytest.raises(ParameterError):
        SelfCorrecting(object())


def test_support_index_flags_low_support_and_keeps_the_highest_s():
    """index="s": frames whose box has less than s_min of its pixels on the granular
    foreground are re-tracked and the alternative of highest s is kept."""
    frames, box = _frames(20)
    wrapped = SelfCorrecting(RESpTmpTracker(), index="s", s_min=1.0)  # every frame below 1
    tracks = _run(wrapped, frames, box)[1:]
    assert wrapped.corrections == sum(t.diagnostics["s_first"] < 1.0 for t in tracks) > 0
    for t in tracks:
        d = t.diagnostics
        assert 0.0 <= d["s_first"] <= d["s"] <= 1.0 and "b" in d
        assert d["corrected"] == (d["s"] > d["s_first"])
    assert wrapped.tracker.config == RESpTmpTracker().config
    never = SelfCorrecting(RESpTmpTracker(), index="s", s_min=0.0)  # s < 0 never holds
    plain = _run(RESpTmpTracker(), frames, box)
    for a, b in zip(plain, _run(never, frames, box)):
        np.testing.assert_array_equal(a.box.as_array(), b.box.as_array())
    assert never.corrections == 0
    with pytest.raises(ParameterError):
        SelfCorrecting(RESpTmpTracker(), index="k")
    with pytest.raises(ParameterError):
        SelfCorrecting(RESpTmpTracker(), index="s", s_min=1.5)
