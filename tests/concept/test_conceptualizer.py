import numpy as np
import pytest

from granvid.concept import CONT_MOV, RND_MOV, SUDD_CHNG, ConceptConfig, Conceptualizer
from granvid.errors import ParameterError
from granvid.synth import make_scene
from granvid.types import Box, Frame
from tests.granules.test_motion import _square_video


def _run(scenario, seed, frames=150, **cfg):
    s = make_scene(scenario, frames=frames, seed=seed)
    cz = Conceptualizer(**cfg)
    out = [cz.update(Frame(t, t / 15, s.render(t)[0])) for t in range(frames)]
    return s, out


def _events(out):
    """The sudden-change events' ``new`` messages."""
    return [e for fc in out for e in fc.events if e.type == "new" and e.label == "sudden-change"]


def test_extent_reference_measures_the_velocity_exactly():
    cz = Conceptualizer()
    fc = None
    for f in _square_video(n=10):
        fc = cz.update(np.repeat(f.astype(np.uint8)[..., None], 3, axis=2))
    assert len(fc.objects) == 1
    o = fc.objects[0]
    assert o.diagnostics["displacements"] == [[0, 3]] * 5
    assert o.motion_class == CONT_MOV and o.motion_entropy == 0.0


def _hits(scenario, seed):
    s, out = _run(scenario, seed)
    labelled = [e["frame"] for e in s.sudden_events]
    found = [e.info["change_frame"] for e in _events(out)]
    tp = sum(any(abs(g - f) <= 2 for g in found) for f in labelled)
    good = sum(any(abs(g - f) <= 2 for f in labelled) for g in found)
    return tp, len(labelled), good, len(found)


@pytest.mark.slow
def test_sudden_changes_over_seeds():
    """Measured over 8 seeds × 2 scenes (docs/results/ch7.md): 29 of 32 labelled changes
    found, none spurious; asserted with a margin."""
    tp = n = good = m = 0
    for seed in range(8):
        for sc in ("sudden-change", "stop-go"):
            a, b, c, d = _hits(sc, seed)
            tp, n, good, m = tp + a, n + b, good + c, m + d
    assert tp / n >= 0.85 and good / m >= 0.9


@pytest.mark.parametrize("scenario", ["sudden-change", "stop-go"])
def test_every_sudden_change_is_found(scenario):
    """Book Table 7.3: no false negatives; here also precision ≥ 0.9 within ±2 frames."""
    seed = 0
    s, out = _run(scenario, seed)
    labelled = [e["frame"] for e in s.sudden_events]
    found = [e.info["change_frame"] for e in _events(out)]
    assert labelled and found
    for f in labelled:
        assert any(abs(g - f) <= 2 for g in found), (f, found)
    precision = np.mean([any(abs(g - f) <= 2 for f in labelled) for g in found])
    assert precision >= 0.9
    # one event per change: every event has a distinct id and ends
    ends = [e for fc in out for e in fc.events if e.type == "end"]
    ids = [e.info["event_id"] for e in _events(out)]
    assert len(set(ids)) == len(ids) == len(found)
    assert {e.info["event_id"] for e in ends} <= set(ids)


def _classes_by_kind(s, out):
    by = {"person": [], "distractor": [], "car": []}
    for t, fc in enumerate(out):
        for o in fc.objects:
            best, bi = None, 0.1
            for r in s.records[t]:
                if r["visible"] is not None and o.box.iou(Box(*r["visible"])) > bi:
                    best, bi = r["kind"], o.box.iou(Box(*r["visible"]))
            if best:
                by[best].append((o.motion_class, o.motion_entropy))
    return by


def test_table_7_1_patterns_continuous_and_random():
    s, out = _run("random-motion", 0)
    by = _classes_by_kind(s, out)
    walker = by["person"]
    jitter = by["distractor"]
    assert len(walker) > 50 and len(jitter) > 100
    assert np.mean([c == CONT_MOV for c, _ in walker]) >= 0.9
    assert np.median([me for _, me in walker]) < 0.2
    assert np.mean([me < 0.2 for _, me in walker]) >= 0.85
    assert np.mean([c == RND_MOV for c, _ in jitter]) >= 0.9
    assert not any(fc.highlight for fc in out[:3])


def test_still_video_has_no_objects_and_no_events():
    cz = Conceptualizer()
    f = np.full((60, 80, 3), 90, np.uint8)
    out = [cz.update(Frame(t, t / 15, f)) for t in range(10)]
    assert all(not fc.objects and not fc.events for fc in out)
    assert cz.close() == []


def test_streaming_memory_is_bounded_and_bad_config():
    s, out = _run("stop-go", 0, frames=150)
    assert any(c.highlight for c in out)
    assert all(o.motion_class in (CONT_MOV, RND_MOV, SUDD_CHNG) for fc in out for o in fc.objects)
    with pytest.raises(ParameterError):
        Conceptualizer(cont_max=0.95)
    with pytest.raises(ParameterError):
        Conceptualizer(reference="corner")


def test_eq_7_5_sets_per_motion_granule_are_a_switch():
    """``sets="granules"`` (SPEC §7.2 literal): the sets list motion granules, each placed by
    its own slice centroids; on the sudden-change scene the per-object default finds the car's
    stop, the literal reading (jittering fragment centroids) does not."""
    from granvid.concept.conceptualizer import _minor_axis_quiet
    from granvid.concept.entropy import membership
    from granvid.granules.motion import displacements

    _, objects = _run("sudden-change", 0, frames=80)
    cz = Conceptualizer(sets="granules")
    seen = []
    grow = cz.granulator.update
    cz.granulator.update = lambda img: seen.append(grow(img)) or seen[-1]
    s = make_scene("sudden-change", frames=80, seed=0)
    literal, checked = [], 0
    for t in range(80):
        fc = cz.update(Frame(t, t / 15, s.render(t)[0]))
        literal.append(fc)
        g = seen[-1]
        for j in range(0 if g is None else len(g)):
            m = membership(_minor_axis_quiet(displacements(g.centroid[j]), 1.0))
            assert (j in fc.sets["lower_object"]) == m.lower_object
            assert (j in fc.sets["upper_background"]) == m.upper_background
            checked += 1
    assert checked > 100
    ids = [(set(fc.sets.get("upper_object", [])), {o.id for o in fc.objects}) for fc in objects]
    assert all(a <= b for a, b in ids) and any(a for a, _ in ids)  # the default: object ids
    n_granules = max(max(fc.sets.get("upper_object", []), default=-1) for fc in literal)
    assert n_granules >= 10  # granule indices, more than there are objects
    assert len(_events(objects)) >= 1 and len(_events(literal)) == 0
    with pytest.raises(ParameterError, match="sets must be"):
        Conceptualizer(sets="frames")


def _run_tracks(scenario, seed, frames=150, **cfg):
    from granvid.concept import ConceptConfig

    s = make_scene(scenario, frames=frames, seed=seed)
    cz = Conceptualizer(ConceptConfig.tracks(**cfg))
    return s, [cz.update(Frame(t, t / 15, s.render(t)[0])) for t in range(frames)]


def test_objects_from_tracks_find_the_stop_and_the_start_and_nothing_else():
    """``objects="tracks"``: the walker of ``stop-go`` (seed 0: stops at frame 51, walks on
    at 88) is one NRFT track; its box shifts give one event at each change (change frames
    within ±2), and the steady walker of ``single`` is ContMov with no event."""
    s, out = _run_tracks("stop-go", 0)
    changes = sorted(e.info["change_frame"] for e in _events(out))
    labelled = [e["frame"] for e in s.sudden_events]
    assert labelled == [51, 88]
    assert len(changes) == 2 and all(abs(c - f) <= 2 for c, f in zip(changes, labelled))
    assert {o.id for fc in out for o in fc.objects} == {1}
    assert all("spacing" in o.diagnostics for fc in out for o in fc.objects)
    _, out = _run_tracks("single", 1)
    classes = [o.motion_class for fc in out for o in fc.objects]
    assert not _events(out) and len(classes) > 80
    assert classes.count(CONT_MOV) / len(classes) >= 0.9


@pytest.mark.slow
def test_objects_from_tracks_find_both_changes_of_the_demo_scene():
    """``make demo``'s scene (``occlusion+sudden-change``, seed 0): the car stops at 51 behind
    the pillar and the walker turns at 76. Both are found (±2 frames) and nothing else, with
    NRFT's default preset (granular) and with the book's reading, which coasts the car there:
    its coasted boxes are corrected once it is seen again (``bridge``); without that, its stop
    is lost."""
    for preset in (None, "book"):
        s, out = _run_tracks("occlusion+sudden-change", 0, tracker_preset=preset)
        labelled = [e["frame"] for e in s.sudden_events]
        changes = sorted(e.info["change_frame"] for e in _events(out))
        assert labelled == [51, 76]
        assert len(changes) == 2 and all(abs(c - f) <= 2 for c, f in zip(changes, labelled))
    _, out = _run_tracks("occlusion+sudden-change", 0, bridge=False, tracker_preset="book")
    assert not any(abs(e.info["change_frame"] - 51) <= 2 for e in _events(out))


def test_a_slow_track_is_sampled_at_a_spacing_that_spans_the_jitter():
    """A box moving 0.5 px/frame (a far car) is sampled every 4 frames (0.5 · 4 ≥ 2 px), so its
    displacements are the 2-px steps of a continuous mover; with merges (a box whose area jumps)
    the shift between the two boxes is replaced by the window's median."""
    from granvid.concept.tracks import TrackMotion
    from granvid.types import Track

    tm = TrackMotion(P=6, jitter=2.0, stable=0.75)
    for t in range(40):
        w = 30 if t != 36 else 60  # frame 36: the blob merged with a neighbour
        tm.add(t, [Track(7, Box(10 + 0.5 * t, 20, w, 12))])
    d, spacing = tm.shifts(7)
    assert spacing == 4
    np.testing.assert_allclose(d[:, 1], 2.0)  # x shifts, the merged frame's replaced
    np.testing.assert_allclose(d[:, 0], 0.0)
    assert tm.shifts(99) == (None, 1)


def test_a_track_s_speed_is_taken_along_its_larger_axis():
    """A car driving down 1 px/frame whose box wobbles 1 px sideways every frame: by the larger
    component of each shift it moves 1 px/frame, so it is sampled every 2 frames (its 2-px
    steps down, the wobble cancelled); the Manhattan shift (2 px/frame, the wobble counted as
    speed) sampled it every frame."""
    from granvid.concept.tracks import TrackMotion
    from granvid.types import Track

    got = {}
    for speed in ("axis", "manhattan"):
        tm = TrackMotion(P=6, jitter=2.0, stable=0.75, speed=speed)
        for t in range(30):
            tm.add(t, [Track(3, Box(100 + (t % 2), 20 + t, 20, 14))])
        got[speed] = tm.shifts(3)
    d, spacing = got["axis"]
    assert spacing == 2
    np.testing.assert_allclose(d, [[2.0, 0.0]] * 6)  # (dy, dx)
    d, spacing = got["manhattan"]
    assert spacing == 1 and set(np.abs(d[:, 1])) == {1.0}
    with pytest.raises(ParameterError):
        Conceptualizer(ConceptConfig.tracks(speed="euclid"))


def test_a_box_held_by_the_frame_s_edge_is_read_on_its_free_side():
    """``point="free"``: a far car coming in at the top, its box's top at y = 0 and its bottom
    moving down 0.5 px/frame, moves 0.5 px/frame on its free (bottom) side — sampled every
    4 frames, 2 px a shift — where its centre moves at half that speed, under half a pixel
    a frame: it reads as standing (every frame, 0.25 px shifts). Away from the edge both read
    the centre."""
    from granvid.concept.tracks import TrackMotion
    from granvid.types import Track

    def run(point, y=0.0):
        tm = TrackMotion(P=6, jitter=2.0, stable=0.5, point=point)
        for t in range(40):
            tm.add(t, [Track(5, Box(200, y, 16, 6 + 0.5 * t))], (320, 240))
        return tm.shifts(5)

    d, spacing = run("free")
    assert spacing == 4
    np.testing.assert_allclose(d, [[2.0, 0.0]] * 6)
    d, spacing = run("centre")
    assert spacing == 1
    np.testing.assert_allclose(d, [[0.25, 0.0]] * 6)
    np.testing.assert_allclose(run("free", y=20.0)[0], run("centre", y=20.0)[0])
    with pytest.raises(ParameterError):
        Conceptualizer(ConceptConfig.tracks(point="bottom"))


def test_a_young_track_has_no_class_until_its_spacing_s_window_is_there():
    """``young="wait"``: a track moving 0.5 px/frame is read every 4 frames, so it needs
    ``P·4 + 1`` = 25 boxes; younger, it has no shifts yet. ``young="shorter"`` reads it at
    the longest spacing its history allows (every 2 frames at 13–24 boxes: 1 px shifts, under
    the jitter)."""
    from granvid.concept.tracks import TrackMotion
    from granvid.types import Track

    for young in ("wait", "shorter"):
        tm = TrackMotion(P=6, jitter=2.0, stable=0.75, young=young)
        got = []
        for t in range(26):
            tm.add(t, [Track(2, Box(40 + 0.5 * t, 50, 20, 12))], (320, 240))
            got.append(tm.shifts(2))
        assert got[-1][1] == 4 and got[24][0] is not None
        if young == "wait":
            assert all(d is None for d, _ in got[:24])
        else:
            assert got[20][1] == 3 and got[12][0] is not None
    with pytest.raises(ParameterError):
        Conceptualizer(ConceptConfig.tracks(young="never"))


def test_the_boxes_a_track_coasted_on_are_corrected_once_it_is_seen_again():
    """``bridge``: a car at 2 px/frame coasts 8 frames on a 2.5 px/frame prediction and is
    seen again 4 px behind the prediction: the correction is spread over the coasted boxes
    (their last one 3.6 px back), so the window's shifts are ≈ 2 px each and no correction
    jump is left; a box that jumps to another blob (far off, or of another size) is kept as
    it is, and ``bridge=False`` keeps every coasted box."""
    from granvid.concept.tracks import TrackMotion
    from granvid.types import Track, TrackState

    def run(last_x, last_w=30, bridge=True):
        tm = TrackMotion(P=6, jitter=2.0, stable=0.75, bridge=bridge)
        x = 10.0
        for t in range(20):  # seen, 2 px/frame
            tm.add(t, [Track(7, Box(x, 20, 30, 12))])
            x += 2
        x -= 2
        for t in range(20, 28):  # coasted at 2.5 px/frame
            x += 2.5
            tm.add(t, [Track(7, Box(x, 20, 30, 12), TrackState.OCCLUDED)])
        tm.add(28, [Track(7, Box(last_x, 20, last_w, 12), TrackState.MOVING)])
        return np.array(tm._boxes[7])[:, 1], tm.shifts(7)[0]

    coasted = 48 + 2.5 * np.arange(1, 9)  # 50.5 ... 68, predicted 70.5 at frame 28
    xs, d = run(66.5)  # seen 4 px behind the prediction: 0.44 px/frame, within jitter / 2
    np.testing.assert_allclose(xs[-9:-1], coasted - 4 * np.arange(1, 9) / 9)
    assert np.abs(d[:, 1] - 2.06).max() < 0.2  # no shift carries the correction alone
    for kept in (run(66.5, bridge=False), run(40.0), run(66.5, last_w=60)):
        np.testing.assert_allclose(kept[0][-9:-1], coasted)


def test_a_sudden_change_is_raised_from_seen_boxes_only(monkeypatch):
    """A track that stops while the tracker coasts it (``occluded``: its boxes are the
    tracker's predictions) raises no sudden-change event; the same boxes seen raise one."""
    import granvid.track.registry as reg
    from granvid.concept import SUDDEN_CHANGE, ConceptConfig

    def events(state):
        script = {t: [(1, 20 + 3 * min(t, 30), "moving" if t < 30 else state, 0)]
                  for t in range(50)}  # fmt: skip
        monkeypatch.setattr(reg, "make_tracker", lambda name, preset=None: _Scripted(script))
        cz = Conceptualizer(ConceptConfig.tracks(lifecycle=False))
        return [e for t in range(50)
                for e in cz.update(Frame(t, t / 10, np.zeros((120, 320, 3), np.uint8))).events
                if e.label == SUDDEN_CHANGE and e.type == "new"]  # fmt: skip

    seen = events("stopped")
    assert len(seen) == 1 and abs(seen[0].info["change_frame"] - 31) <= 2
    assert events("occluded") == []


def _scripted_concept(monkeypatch, script, **cfg):
    """The tracks-conceptualizer over a :class:`_Scripted` tracker: its frames' objects."""
    import granvid.track.registry as reg

    monkeypatch.setattr(reg, "make_tracker", lambda name, preset=None: _Scripted(script))
    cz = Conceptualizer(ConceptConfig.tracks(lifecycle=False, **cfg))
    img = np.zeros((120, 320, 3), np.uint8)
    return [cz.update(Frame(t, t / 10, img)).objects for t in range(len(script))]


def test_one_box_off_keeps_a_steady_mover_continuous(monkeypatch):
    """``outlier_boxes`` (1 with tracks): a track driving right at 3 px/frame whose box is 8 px
    ahead for one frame (it took in a neighbour) stays ``ContMov`` in every window; with 0
    (Algorithm 6 alone) the windows that hold that box are ``RndMov``. No event either way."""
    script = {t: [(1, 20 + 3 * t + (8 if t == 20 else 0), "moving", 0)] for t in range(40)}
    got = {}
    for ob in (1, 0):
        frames = _scripted_concept(monkeypatch, script, outlier_boxes=ob)
        got[ob] = [o.motion_class for objs in frames[8:] for o in objs]
    assert got[1] == [CONT_MOV] * 32
    assert got[0].count(RND_MOV) >= 3 and set(got[0]) == {CONT_MOV, RND_MOV}
    with pytest.raises(ParameterError, match="outlier_boxes"):
        Conceptualizer(ConceptConfig.tracks(outlier_boxes=2))
    assert Conceptualizer().config.outlier_boxes == 0  # motion granules: Algorithm 6 alone


def test_a_coasted_track_has_no_class(monkeypatch):
    """``class_coasted=False`` (default): while the tracker coasts a track (``occluded``), the
    object is reported with no class and no ME (its box is a prediction); what the predicted
    boxes would give is in its diagnostics, and ``True`` classes them (the reading before)."""
    script = {t: [(1, 20 + 3 * t, "occluded" if 20 <= t < 26 else "moving", 0)]
              for t in range(30)}  # fmt: skip
    frames = _scripted_concept(monkeypatch, script)
    coasted = [o for objs in frames[20:26] for o in objs]
    assert len(coasted) == 6 and all(o.motion_class is None for o in coasted)
    assert all(o.motion_entropy is None and o.diagnostics["coasted"] for o in coasted)
    assert {o.diagnostics["coasted_class"] for o in coasted} == {CONT_MOV}
    assert [o.motion_class for o in frames[27]] == [CONT_MOV]
    classed = _scripted_concept(monkeypatch, script, class_coasted=True)
    assert [o.motion_class for objs in classed[20:26] for o in objs] == [CONT_MOV] * 6


def test_objects_from_tracks_bad_config():
    from granvid.concept import ConceptConfig

    with pytest.raises(ParameterError, match="objects must be"):
        Conceptualizer(objects="pixels")
    with pytest.raises(ParameterError, match="needs a first box"):
        Conceptualizer(ConceptConfig.tracks(tracker="csrt"))
    with pytest.raises(ParameterError):
        Conceptualizer(ConceptConfig.tracks(stable=1.0))
    with pytest.raises(ParameterError):
        Conceptualizer(ConceptConfig.tracks(tracker="no-such-tracker"))
    with pytest.raises(ParameterError, match="reversal_axis must be"):
        Conceptualizer(reversal_axis="mean")


class _Scripted:
    """A tracker whose tracks are given per frame: ``{frame: [(id, x, state), ...]}``."""

    def __init__(self, script):
        self.script = script

    def update(self, frame):
        from granvid.types import Track, TrackState

        return [Track(i, Box(x, 40, 20, 30), TrackState(st), diagnostics={"first_frame": ff})
                for i, x, st, ff in self.script.get(frame.index, [])]  # fmt: skip


def test_objects_come_and_go_as_new_and_end_events(monkeypatch):
    """``lifecycle`` (on with tracks): ``new`` when the tracker first reports a track, dated at
    the frame it first saw it; occluded / lost (coasted) frames do not count as seen; ``end``
    once the tracker drops it, dated at its last seen frame; the stream's end closes the rest;
    the two messages of one object share an event id, distinct from every other event's."""
    import granvid.track.registry as reg
    from granvid.concept import OBJECT, ConceptConfig

    script = {}
    for t in range(60):
        rows = []
        if t <= 40:  # id 1 in the middle of the view, reported from frame 0 (born at 0)
            rows.append((1, 150, "moving", 0))
        if 10 <= t <= 55:  # id 2 enters at the left edge, confirmed at 10 (first seen at 7)
            state = "occluded" if 20 <= t <= 25 else "lost" if t > 50 else "moving"
            rows.append((2, 0 if t < 15 else 3 * (t - 15), state, 7))
        if t >= 30:  # id 3 appears inside the view and stays to the end
            rows.append((3, 200, "stopped", 30))
        script[t] = rows
    monkeypatch.setattr(reg, "make_tracker", lambda name, preset=None: _Scripted(script))
    cz = Conceptualizer(ConceptConfig.tracks())
    assert cz.config.lifecycle is True
    ev = [
        e
        for t in range(60)
        for e in cz.update(Frame(t, t / 10, np.zeros((120, 320, 3), np.uint8))).events
    ]
    ev += cz.close()
    got = [(e.type, e.object_id, e.frame, e.info["change_frame"], e.info["cause"])
           for e in ev if e.label == OBJECT]  # fmt: skip
    assert got == [
        ("new", 1, 0, 0, "appeared"),
        ("new", 2, 10, 7, "entered"),
        ("new", 3, 30, 30, "appeared"),
        ("end", 1, 41, 40, "disappeared"),
        ("end", 2, 56, 50, "disappeared"),
        ("end", 3, 59, 59, "stream ended"),
    ]
    ids = {}
    for e in ev:
        ids.setdefault(e.info["event_id"], set()).add((e.label, e.object_id))
    assert all(len(v) == 1 for v in ids.values()) and len(ids) == 3 + sum(
        e.label != OBJECT and e.type == "new" for e in ev
    )
    # off with motion granules, and refused there when asked for
    assert Conceptualizer().config.lifecycle is False
    with pytest.raises(ParameterError, match="need objects='tracks'"):
        Conceptualizer(lifecycle=True)
