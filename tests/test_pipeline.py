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
