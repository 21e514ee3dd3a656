import pytest

import granvid
from granvid.synth import make_scene


def test_analyze_tracks_classes_and_trusts_in_one_pass(tmp_path):
    scene = make_scene("sudden-change", frames=70, seed=0)
    scene.write(tmp_path / "s")
    labelled = [e["frame"] for e in scene.sudden_events]
    results = list(granvid.analyze(tmp_path / "s"))
    assert len(results) == 70 and set(results[-1].timings) == {"track", "concept", "trust"}
    tracked = [t for r in results for t in r.tracks]
    assert tracked, "NRFT confirmed no track"
    classed = [t for t in tracked if t.motion_class]
    trusted = [t for t in tracked if "k" in t.diagnostics]
    assert len(classed) >= 0.5 * len(tracked) and len(trusted) >= 0.5 * len(tracked)
    assert all(0 <= t.diagnostics["k"] <= 1 for t in trusted)
    news = [e for r in results for e in r.events if e.type == "new"]
    assert any(abs(e.info["change_frame"] - f) <= 2 for e in news for f in labelled)


def test_analyze_conceptualizes_its_own_tracks_once(tmp_path):
    """``Conceptualizer(ConceptConfig.tracks(), tracker=T)`` in the main job: the tracker runs
    once per frame, the conceptualized objects are its tracks (same ids, same boxes), and the
    objects' new / end events come with them; the ``appear`` scene's car and second walker
    enter at frames 40 and 77 (a quarter in view), its car leaves at 109."""
    from granvid.concept import OBJECT, ConceptConfig, Conceptualizer
    from granvid.errors import ParameterError
    from granvid.pipeline import Analyzer
    from granvid.track.nrft import NRFTTracker

    class Counting(NRFTTracker):
        calls = 0

        def update(self, frame):
            Counting.calls += 1
            return super().update(frame)

    scene = make_scene("appear", frames=150, seed=0)
    tracker = Counting()
    cz = Conceptualizer(ConceptConfig.tracks(), tracks_from=tracker)
    results = list(granvid.analyze(scene.write(tmp_path / "s"), analyzer=Analyzer(
        tracker=tracker, conceptualizer=cz)))  # fmt: skip
    assert Counting.calls == len(results) == 150
    for r in results:
        boxes = {t.id: t.box for t in r.tracks}
        assert all(o.id in boxes and o.box == boxes[o.id] for o in r.concept.objects)
    ev = [e for r in results for e in r.events if e.label == OBJECT] + cz.close()
    new = sorted(e.info["change_frame"] for e in ev if e.type == "new")
    end = [e.info["change_frame"] for e in ev if e.type == "end" and e.info["cause"] == "left"]
    assert len(new) == 3 and new[0] <= 5 and abs(new[1] - 40) <= 5 and abs(new[2] - 77) <= 5
    assert len(end) == 1 and abs(end[0] - 109) <= 5
    with pytest.raises(ParameterError, match="tracks_from is given"):
        Conceptualizer(tracks_from=tracker)
