"""Each output of granvid.outputs alone, and the run loop's guarantees (granvid.run)."""

import json

import numpy as np
import pytest

from granvid import outputs as o
from granvid.errors import ParameterError
from granvid.run import Step, prepare_output, run, run_frames
from granvid.types import Box, Frame, FrameResult, Track, TrackState


def _frame(i, shape=(24, 32, 3), value=90):
    return Frame(i, i / 10, np.full(shape, value, np.uint8))


def _tracks(i):
    return [Track(1, Box(2 + i, 3, 8, 6), TrackState.MOVING), Track(2, Box(20, 10, 5, 5))]


def _steps(n=4):
    return [Step(_frame(i), FrameResult(i, i / 10, _tracks(i)), 0.001) for i in range(n)]


def _feed(out, steps):
    for s in steps:
        out.write(s)
    return out.close()


def test_track_file_writes_source_pixels_in_both_formats(tmp_path):
    keys = _feed(o.TrackFile(tmp_path, (0.5, 0.5)), _steps())  # processed at half size
    rows = (tmp_path / "tracks.txt").read_text().splitlines()
    assert keys["tracks"] == 2 and len(rows) == 8
    assert rows[0].split(",")[:6] == ["1", "1", "5.00", "7.00", "16.00", "12.00"]  # 1-based
    keys = _feed(o.TrackFile(tmp_path, (0.5, 0.5), "json"), _steps(1))
    first = json.loads((tmp_path / "tracks.jsonl").read_text().splitlines()[0])
    assert first["box"] == [4.0, 6.0, 16.0, 12.0] and first["state"] == "moving"
    assert keys["files"]["tracks"].endswith("tracks.jsonl")


def _confirmed_late(n=5, at=3):
    """Track 1 in every frame; track 2 reported from frame ``at`` on, seen while tentative at
    frames 0 and 2 (missed at 1): its ``tentative`` diagnostic on its first reported frame."""
    steps = []
    for i in range(n):
        ts = [Track(1, Box(2 + i, 3, 8, 6))]
        if i >= at:
            diag = {"tentative": [(0, Box(10, 10, 4, 4)), (2, Box(12, 10, 4, 4)),
                                  (at, Box(13, 10, 4, 4))]} if i == at else {}  # fmt: skip
            ts.append(Track(2, Box(13 + i - at, 10, 4, 4), diagnostics=diag))
        steps.append(Step(_frame(i), FrameResult(i, i / 10, ts), 0.001))
    return steps


def test_track_file_backfills_a_track_from_where_it_was_first_seen(tmp_path):
    keys = _feed(o.TrackFile(tmp_path, (1.0, 1.0)), _confirmed_late())
    rows = [r.split(",")[:3] for r in (tmp_path / "tracks.txt").read_text().splitlines()]
    # frames 1-3 (MOT's 1-based) of track 2 written when it was confirmed, then sorted; the
    # missed frame between two sightings interpolated
    assert [(int(f), int(i)) for f, i, _ in rows] == sorted(
        [(f, 1) for f in range(1, 6)] + [(f, 2) for f in range(1, 6)]
    )
    assert [float(x) for f, i, x in rows if i == "2"] == [11.0, 12.0, 13.0, 14.0, 15.0]
    assert keys["backfilled"] == 3 and keys["tracks"] == 2
    keys = _feed(o.TrackFile(tmp_path, (1.0, 1.0), backfill=False), _confirmed_late())
    assert keys["backfilled"] == 0
    assert len((tmp_path / "tracks.txt").read_text().splitlines()) == 5 + 2
    _feed(o.TrackFile(tmp_path, (0.5, 0.5), "json"), _confirmed_late())
    recs = [json.loads(x) for x in (tmp_path / "tracks.jsonl").read_text().splitlines()]
    assert [(r["frame"], r["id"]) for r in recs] == sorted((r["frame"], r["id"]) for r in recs)
    early = [r for r in recs if r["id"] == 2 and r["frame"] < 3]
    assert [r["state"] for r in early] == ["tentative"] * 3
    assert early[0]["box"] == [20.0, 20.0, 8.0, 8.0]  # source pixels
    assert all("tentative" not in r for r in recs)  # the list itself is not repeated


def test_mot_measures_count_the_backfilled_boxes(tmp_path):
    gt = tmp_path / "gt.txt"
    gt.write_text("".join(f"{i + 1},9,{11 + i},10,4,4,1,1,1\n" for i in range(5)))
    on = _feed(o.MOTMeasures(gt, (1.0, 1.0), tmp_path), _confirmed_late())
    off = _feed(o.MOTMeasures(gt, (1.0, 1.0), tmp_path, backfill=False), _confirmed_late())
    # track 1 is a false positive in every frame either way; track 2 covers the object from
    # frame 0 with the backfill, from frame 3 without it (3 misses)
    assert on["MOTA"] == pytest.approx((5 - 5) / 5) and off["MOTA"] == pytest.approx(-3 / 5)


def test_table_takes_one_row_many_rows_or_none(tmp_path):
    def rows(s):
        return None if s.frame.index == 0 else [{"frame": s.frame.index, "n": k} for k in (1, 2)]

    keys = _feed(o.Table(tmp_path / "t.csv", ["frame", "n"], rows, key="t"), _steps(3))
    assert (tmp_path / "t.csv").read_text().splitlines() == [
        "frame,n", "1,1", "1,2", "2,1", "2,2",
    ]  # fmt: skip
    assert keys == {"files": {"t": str(tmp_path / "t.csv")}}


def test_annotated_video_and_pictures_skip_frames_without_a_picture(tmp_path):
    import av

    def draw(s):
        return None if s.frame.index == 1 else s.frame.image

    keys = _feed(o.AnnotatedVideo(tmp_path / "v.mp4", 10.0, draw), _steps(4))
    with av.open(str(tmp_path / "v.mp4")) as c:
        assert sum(1 for _ in c.decode(video=0)) == 3
    assert keys["files"]["video"].endswith("v.mp4")
    assert _feed(o.AnnotatedVideo(tmp_path / "none.mp4", 10.0, lambda s: None), _steps(2)) == {}
    pics = o.PictureFiles(tmp_path, draw, prefix="p_")
    keys = _feed(pics, _steps(3))
    assert pics.n == 2 and sorted(p.name for p in tmp_path.glob("p_*.png")) == [
        "p_000000.png", "p_000002.png",
    ]  # fmt: skip


def test_mot_measures_against_the_tracks_own_ground_truth(tmp_path):
    gt = tmp_path / "gt.txt"
    gt.write_text(
        "".join(f"{i + 1},7,{3 + i},4,8,6,1,1,1\n{i + 1},8,21,11,5,5,1,1,1\n" for i in range(4))
    )
    keys = _feed(o.MOTMeasures(gt, (1.0, 1.0), tmp_path), _steps())
    assert keys["MOTA"] == 1.0 and keys["IDF1"] == 1.0 and keys["IDSW"] == 0
    assert json.loads((tmp_path / "mot.json").read_text())["GT"] == 8
    assert _feed(o.MOTMeasures(gt, (1.0, 1.0), tmp_path), []) == {}  # no frame, no measure


def test_otb_measures_evaluate_the_frames_that_have_a_box(tmp_path, capsys):
    gt = tmp_path / "g.txt"
    gt.write_text("".join(f"{3 + i},4,8,6\n" for i in range(2)))  # 2 boxes, 4 frames
    keys = _feed(o.OTBMeasures(gt, (1.0, 1.0), tmp_path, last_index=3), _steps())
    assert "has 2 boxes but the video runs to frame 3" in capsys.readouterr().err
    assert keys["evaluated_frames"] == 2 and keys["mean_iou"] == pytest.approx(1.0)


def test_tracker_info_reports_the_config_and_the_camera(tmp_path):
    from granvid.segment.camera import Stabilized
    from granvid.track.nrft import NRFTTracker

    tracker = Stabilized(NRFTTracker(), register=False)
    keys = _feed(o.TrackerInfo(tracker, "nrft"), [])
    assert keys["method"] == "nrft" and keys["config"]["thr"] == 30.0
    assert keys["camera_motion_frames"] == []


def test_trust_files_rows_frames_plot_and_means(tmp_path):
    rows = [{"id": 1, "k": 0.9, "f": 3.0, "b": 0.1, "flagged": False},
            {"id": 2, "k": 0.5, "f": 30.0, "b": 0.6, "flagged": True}]  # fmt: skip
    steps = [Step(_frame(i), rows if i else [], 0.0) for i in range(3)]
    out = o.TrustFiles(tmp_path, per_frame=True, limits=(0.7, 25.0, 0.5))
    keys = _feed(out, steps)
    assert keys["flagged_frames"] == [1, 2] and (tmp_path / "trust.png").is_file()
    assert len((tmp_path / "trust.csv").read_text().splitlines()) == 1 + 4
    assert len((tmp_path / "frames.csv").read_text().splitlines()) == 1 + 2
    m = out.means()
    assert m["k"] == pytest.approx(0.7) and m["flagged_share"] == 1.0


def test_mask_files_and_cdnet_measures(tmp_path):
    import cv2

    root = tmp_path / "cd"
    (root / "groundtruth").mkdir(parents=True)
    gt = np.zeros((24, 32), np.uint8)
    gt[5:10, 5:10] = 255
    for i in (1, 2):
        cv2.imwrite(str(root / "groundtruth" / f"gt{i:06d}.png"), gt)
    (root / "temporalROI.txt").write_text("1 2\n")
    steps = [Step(_frame(i), gt > 0, 0.0) for i in range(2)]
    with pytest.raises(ParameterError, match="drop --height"):
        o.CDnetMeasures(root, (16, 12), tmp_path, "x")
    keys = _feed(o.CDnetMeasures(root, (32, 24), tmp_path, "x"), steps)
    assert keys["F"] == 1.0 and keys["PWC"] == 0.0
    _feed(o.MaskFiles(tmp_path / "m"), steps)
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == ["bin000001.png", "bin000002.png"]


def test_concept_files_and_report_from_a_real_conceptualizer(tmp_path):
    from granvid.concept import Conceptualizer
    from granvid.synth import make_scene

    scene = make_scene("sudden-change", frames=60, seed=0)
    cz = Conceptualizer()
    concept = o.ConceptFiles(tmp_path, end=cz.close, draw=lambda s: s.frame.image)
    report = o.Report(tmp_path / "report.html", "t", [concept])
    frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(60)]
    stats = run_frames(frames, cz.update, [concept, report], show_progress=False)
    assert stats.keys["events"] >= 1 and stats.keys["highlights"] >= 0
    lines = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert {x["type"] for x in lines} >= {"new", "end"}  # open events ended at close
    assert report.finish({"frames": 60, "fps": 10.0, **stats.keys}) == {
        "report": str(tmp_path / "report.html")
    }
    assert "Motion entropy over time" in (tmp_path / "report.html").read_text()


def test_concept_report_scores_labelled_events_and_shows_its_thresholds(tmp_path):
    """``--gt-events``: the summary and the report say how many labelled changes an event found
    (±2 frames); the ME plot's lines are the thresholds the conceptualizer decides by; every
    highlight JPEG carries its frame and timecode."""
    import re

    import cv2

    from granvid.concept import Conceptualizer
    from granvid.synth import make_scene

    scene = make_scene("sudden-change", frames=80, seed=0)
    labelled = sorted(e["frame"] for e in scene.sudden_events)
    cz = Conceptualizer(sudden_min=0.85)
    concept = o.ConceptFiles(tmp_path, end=cz.close, thresholds=(0.2, 0.85),
                             labelled=[*labelled, 79])  # fmt: skip
    report = o.Report(tmp_path / "report.html", "t", [concept])
    frames = [Frame(t, t / 15, scene.render(t)[0]) for t in range(80)]
    stats = run_frames(frames, cz.update, [concept, report], show_progress=False)
    found = sum(any(abs(g - f) <= 2 for g in stats.keys["event_frames"]) for f in labelled)
    assert found >= 1 and stats.keys["labelled_found"] == found  # frame 79: nothing there
    assert stats.keys["labelled_events"] == [*labelled, 79]
    report.finish({"frames": 80, **stats.keys})
    html = (tmp_path / "report.html").read_text()
    assert f"Found {found} of {len(labelled) + 1} labelled events" in html
    assert re.search(r"labelled events found \(±2\)\s*<b>" + f"{found} of", html)
    assert "highlight frames (ME &gt; 0.85)" in html or "highlight frames (ME > 0.85)" in html
    jpgs = sorted((tmp_path / "highlights").glob("*.jpg"))
    assert jpgs
    # the stamp: a dark box with light text in the bottom-left corner of every highlight
    corner = cv2.imread(str(jpgs[0]))[-12:, :60].astype(int)
    assert corner.min() < 40 and corner.max() > 200


@pytest.mark.parametrize("background", [0, 255, 128])
def test_frame_labels_are_legible_on_light_and_dark_frames(background):
    from granvid.io.writers import annotate, stamp

    img = np.full((120, 160, 3), background, np.uint8)
    tracks = [Track(k, Box(10 + 45 * k, 50, 30, 30), motion_class=c)
              for k, c in enumerate(("ContMov", "RndMov", "SuddChng"))]  # fmt: skip
    out = stamp(annotate(img, tracks, frame_index=7, color_by="class", label="EVENT"), "00:00:01")
    luma = out @ np.array([0.299, 0.587, 0.114])
    for x, y in [(2, 2), *[(12 + 45 * k, 42) for k in range(3)], (2, 112)]:
        patch = luma[max(y - 4, 0) : y + 6, x : x + 40]  # each label: text against its box
        assert patch.max() - patch.min() > 120, (x, y)


def test_event_frames_from_a_scene_a_list_or_lines(tmp_path):
    from granvid.errors import FormatError
    from granvid.io.groundtruth import read_event_frames
    from granvid.synth import make_scene

    scene = make_scene("sudden-change", frames=80, seed=0)
    scene.write(tmp_path / "s")
    assert read_event_frames(tmp_path / "s" / "gt.json") == sorted(
        {e["frame"] for e in scene.sudden_events})  # fmt: skip
    (tmp_path / "l.json").write_text('[30, 12, {"frame": 5}]')
    assert read_event_frames(tmp_path / "l.json") == [5, 12, 30]
    (tmp_path / "e.txt").write_text("# labelled\n40\n\n7  # a stop\n")
    assert read_event_frames(tmp_path / "e.txt") == [7, 40]
    (tmp_path / "bad.txt").write_text("7\nten\n")
    with pytest.raises(FormatError, match="bad.txt:2: expected one frame number"):
        read_event_frames(tmp_path / "bad.txt")
    (tmp_path / "bad.json").write_text('{"events": 3}')
    with pytest.raises(FormatError, match="bad.json"):
        read_event_frames(tmp_path / "bad.json")


class _Source:
    """A VideoSource stand-in: frames, then maybe an error."""

    def __init__(self, n, fail_at=None, count=None):
        self.n, self.fail_at, self.frame_count = n, fail_at, count or n
        self.size, self.description, self.closed = (32, 24), "fake", False

    def __iter__(self):
        for i in range(self.n):
            if i == self.fail_at:
                raise RuntimeError("bad packet\nsecond line")
            yield _frame(i)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.closed = True


class _Closes:
    def __init__(self):
        self.seen, self.closed = 0, False

    def write(self, step):
        self.seen += 1

    def close(self):
        self.closed = True
        return {"events": self.seen}


def test_run_writes_the_summary_after_an_error_and_an_interrupt(tmp_path):
    out, src = _Closes(), _Source(6, fail_at=3)
    with pytest.raises(RuntimeError):
        run(src, lambda f: None, [out], command="track", out=tmp_path)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["frames"] == 3 and s["error"] == "RuntimeError: bad packet" and s["events"] == 3
    assert out.closed and src.closed

    def stage(f):
        if f.index == 2:
            raise KeyboardInterrupt
        return None

    with pytest.raises(KeyboardInterrupt):
        run(_Source(6), stage, [_Closes()], command="track", out=tmp_path / "i")
    s = json.loads((tmp_path / "i" / "summary.json").read_text())
    assert s["interrupted"] and s["frames"] == 2 and "error" not in s


def test_run_marks_a_truncated_source_and_reports_speed_apart_from_the_first_frame(
    tmp_path, capsys
):
    s = run(_Source(4, count=10), lambda f: None, [], command="segment", out=tmp_path)
    assert s["truncated"] and s["frames_expected"] == 10
    assert "4 of the 10" in capsys.readouterr().err
    assert s["fps"] > 0 and s["method_fps"] > 0 and s["first_frame_s"] >= 0


def test_run_primes_the_stage_with_a_file_s_first_frames_and_then_runs_them_all(
    tmp_path, monkeypatch
):
    """``prime_frames``: the first K frames go to the stage's ``prime`` once, before the
    first frame is processed, and then through the stage like every other; a live source,
    or a stage with nothing to prime, is not primed."""
    import granvid.run

    calls = []

    class Stage:
        def prime(self, images):
            calls.append(("prime", len(images), float(images[0].mean())))
            return True

        def __call__(self, f):
            calls.append(("frame", f.index))

    s = run(_Source(6), Stage(), [], command="track", out=tmp_path / "a", prime_frames=4)
    assert calls[0] == ("prime", 4, float(_frame(0).image.mean()))
    assert calls[1:] == [("frame", i) for i in range(6)]
    assert s["primed_frames"] == 4 and s["frames"] == 6
    calls.clear()
    s = run(_Source(3), Stage(), [], command="track", out=tmp_path / "b", prime_frames=60)
    assert calls[0][:2] == ("prime", 3) and s["primed_frames"] == 3 and s["frames"] == 3
    live = _Source(3)
    live.live = True
    calls.clear()
    s = run(live, Stage(), [], command="track", out=tmp_path / "c", prime_frames=4)
    assert s["primed_frames"] == 0 and calls[0] == ("frame", 0)
    s = run(_Source(2), Stage(), [], command="trust", out=tmp_path / "f")
    assert "primed_frames" not in s
    s = run(_Source(3), lambda f: None, [], command="track", out=tmp_path / "d", prime_frames=2)
    assert s["primed_frames"] == 0 and s["frames"] == 3
    with pytest.raises(ParameterError, match="prime"):
        run(_Source(3), Stage(), [], command="track", out=tmp_path / "e", prime_frames=-1)
    calls.clear()  # at most PRIME_BYTES of frames are held
    monkeypatch.setattr(granvid.run, "PRIME_BYTES", 2 * _frame(0).image.nbytes)
    s = run(_Source(6), Stage(), [], command="track", out=tmp_path / "h", prime_frames=5)
    assert calls[0][:2] == ("prime", 2) and s["primed_frames"] == 2 and s["frames"] == 6
    monkeypatch.undo()
    calls.clear()  # a corrupt frame within the first K: the frames before it still count
    with pytest.raises(RuntimeError, match="bad packet"):
        run(_Source(6, fail_at=3), Stage(), [], command="track", out=tmp_path / "g",
            prime_frames=5)  # fmt: skip
    s = json.loads((tmp_path / "g" / "summary.json").read_text())
    assert calls == [("prime", 3, calls[0][2]), ("frame", 0), ("frame", 1), ("frame", 2)]
    assert s["frames"] == 3 and s["primed_frames"] == 3 and "bad packet" in s["error"]


def test_prepare_output_refuses_another_runs_folder_unless_forced(tmp_path):
    out = tmp_path / "o"
    prepare_output(out)
    (out / "tracks.txt").write_text("x")
    (out / "keep.txt").write_text("mine")
    listed = {"tracks": str(out / "tracks.txt"), "outside": str(tmp_path)}
    (out / "summary.json").write_text(json.dumps({"files": listed}))
    with pytest.raises(ParameterError, match="another run's results"):
        prepare_output(out)
    prepare_output(out, reuse=True)  # watch, bench: only their summary is replaced
    prepare_output(out, force=True)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"] and tmp_path.is_dir()
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="not a folder"):
        prepare_output(tmp_path / "file")


def test_an_output_that_fails_to_close_does_not_hide_the_error_or_skip_the_others(tmp_path):
    class Breaks(_Closes):
        def close(self):
            raise OSError("disk full")

    good = _Closes()
    with pytest.raises(RuntimeError, match="bad packet"):  # the first error wins
        run(_Source(6, fail_at=2), lambda f: None, [Breaks(), good], command="x", out=tmp_path)
    assert good.closed
    assert json.loads((tmp_path / "summary.json").read_text())["error"].startswith("RuntimeError")
    with pytest.raises(OSError, match="disk full"):  # alone, the close failure is the error
        run(_Source(3), lambda f: None, [Breaks()], command="x", out=tmp_path / "b")
    assert "disk full" in json.loads((tmp_path / "b" / "summary.json").read_text())["error"]
