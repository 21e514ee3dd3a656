import json
import os
import subprocess
import sys

import numpy as np
import pytest

from granvid.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert "granvid 0." in capsys.readouterr().out


def test_help_loads_no_method():
    """``granvid --help`` (and every verb's parser, built at start-up) names the methods without
    loading them: no numba kernels, SciPy or OpenCV, so the CLI and ``batch``'s front end start
    fast. A fresh interpreter, since this one has them loaded already."""
    code = (
        "import sys\n"
        "from granvid.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('numba', 'scipy', 'cv2', 'torch', 'granvid.granules._kernels')"
        " if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]"


def test_lazy_package_exports():
    import granvid.granules as G
    import granvid.track as T

    assert "SpatioColor" in dir(G) and "RESpTmpTracker" in dir(T)
    from granvid.granules import Granulation, SpatioColor
    from granvid.granules.methods import SpatioColor as S2

    assert SpatioColor is S2 and Granulation.__module__ == "granvid.granules.base"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        G.nope  # noqa: B018


def test_synth_then_info(tmp_path, capsys):
    out = tmp_path / "s"
    rc, _, err = run(
        capsys,
        "synth",
        str(out),
        "--scenario",
        "occlusion",
        "--length",
        "20",
        "--seed",
        "1",
        "--size",
        "160x120",
    )
    assert rc == 0, err
    summ = json.loads((out / "summary.json").read_text())
    assert summ["frames"] == 20 and summ["size"] == [160, 120]
    rc, text, _ = run(capsys, "info", str(out), "--json")
    info = json.loads(text)
    assert info["frames"] == 20 and info["size"] == [160, 120] and info["fps"] == 15.0


@pytest.mark.parametrize(
    "argv, code, needle",
    [
        (["info", "/no/such/file.mp4"], 1, "no such file"),
        (["synth", "OUT", "--size=-3x4"], 2, "size"),
        (["synth", "OUT", "--fps", "0"], 2, "fps"),
        (["synth", "OUT", "--scenario", "bogus"], 2, "unknown scenario"),
        (["synth", "OUT", "--length", "0"], 2, "length"),
        (["synth", "OUT", "--frames", "20"], 2, "use --length 20"),
        (["bench", "nosuchsuite"], 2, "unknown benchmark suite"),
    ],
)
def test_user_mistakes_one_line_no_traceback(tmp_path, capsys, argv, code, needle):
    argv = [a.replace("OUT", str(tmp_path / "o")) for a in argv]
    rc, _, err = run(capsys, *argv)
    assert rc == code
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in err


def test_corrupt_video_via_console_script(tmp_path):
    bad = tmp_path / "bad.avi"
    bad.write_bytes(b"RIFF" + b"\x00" * 500)
    p = subprocess.run(
        [sys.executable, "-m", "granvid", "info", str(bad)], capture_output=True, text=True
    )
    assert p.returncode == 1
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_usage_error_exit_2(capsys):
    with pytest.raises(SystemExit) as e:
        main(["synth"])
    assert e.value.code == 2


def test_demo(tmp_path, capsys):
    """``make demo``'s job: its scene (150 frames, seed 0) tracked, conceptualized from the
    tracks, both labelled sudden changes found (the car's stop behind the pillar at 51, the
    walker's turn at 76)."""
    rc, out, err = run(capsys, "demo", "-o", str(tmp_path / "d"))
    assert rc == 0, err
    d = tmp_path / "d"
    s = json.loads((d / "summary.json").read_text())
    assert s["frames"] == 150 and {"MOTA", "IDF1", "IDSW", "HOTA", "events", "reduction"} <= set(s)
    assert s["tracks"] >= 2 and s["MOTA"] > 0.3 and s["object_events"]["new"] >= 3
    ev = json.loads((d / "labelled_events.json").read_text())
    assert ev["labelled"] == [51, 76] and ev["found_within_2"] == [51, 76]
    assert "2 of 2 found" in out
    for name in ("gt_overlay.mp4", "analysis.mp4"):
        assert (d / name).stat().st_size > 1000
    html = (d / "report.html").read_text()
    assert "Motion entropy over time" in html and "data:image/png;base64," in html
    assert "report.html" in out and "analysis.mp4" in out


def test_granulate_image_and_video(tmp_path, capsys):
    import cv2
    import numpy as np

    img = np.zeros((40, 60, 3), np.uint8)
    img[10:30, 20:50] = (200, 50, 50)
    p = tmp_path / "im.png"
    cv2.imwrite(str(p), img)
    rc, _, err = run(
        capsys,
        "granulate",
        str(p),
        "--method",
        "spatio-color",
        "--thr",
        "50,10",
        "-o",
        str(tmp_path / "g"),
    )
    assert rc == 0, err
    rows = (tmp_path / "g" / "granules.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].split(",")[2] == "2"  # background + rectangle
    out = cv2.imread(str(tmp_path / "g" / "granules_000000.png"))
    assert out.shape[1] > 3 * 60  # input + two panels side by side
    scene = tmp_path / "s"
    from granvid.synth import make_scene

    make_scene("single", frames=9, seed=0, size=(80, 60)).write(scene)
    rc, _, err = run(
        capsys,
        "granulate",
        str(scene),
        "--method",
        "spatio-temporal",
        "--thr",
        "auto",
        "--P",
        "3",
        "--frames",
        "5:7",
        "-o",
        str(tmp_path / "st"),
    )
    assert rc == 0, err
    assert len(list((tmp_path / "st").glob("granules_*.png"))) == 2


def test_granulate_bad_thr(tmp_path, capsys):
    rc, _, err = run(capsys, "granulate", "x.png", "--thr", "abc", "-o", str(tmp_path))
    assert rc == 2 and "--thr" in err


@pytest.fixture(scope="module")
def walker(tmp_path_factory):
    from granvid.synth import make_scene

    root = tmp_path_factory.mktemp("walker") / "single"
    s = make_scene("single", frames=40, seed=0)  # a fast walker, who leaves near the end
    s.write(root)
    gt = root / "groundtruth_rect.txt"
    rows = []
    for t in range(40):
        r = s.records[t][0] if s.records[t] else None
        if r is None or r["visibility"] < 0.5:  # gone: OTB marks such frames 0,0,0,0
            rows.append("0,0,0,0")
            continue
        x, y, w, h = r["visible"]
        rows.append(f"{x + 1:g},{y + 1:g},{w:g},{h:g}")
    gt.write_text("\n".join(rows) + "\n")
    return root


def test_segment_with_ground_truth(walker, tmp_path, capsys):
    out = tmp_path / "seg"
    rc, text, err = run(
        capsys,
        "segment",
        str(walker),
        "--method",
        "granular",
        "--gt",
        str(walker),
        "-o",
        str(out),
        "--save-video",
    )
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["frames"] == 40 and s["F"] > 0.9 and {"Re", "Pr", "PWC"} <= set(s)
    assert len(list((out / "masks").glob("bin*.png"))) == 40
    assert (out / "segmentation.mp4").stat().st_size > 0
    rows = (out / "frames.csv").read_text().splitlines()
    assert rows[0] == "frame,threshold,beta,db,foreground,ms" and len(rows) == 41


def test_segment_spatial_method_and_frame_range(walker, tmp_path, capsys):
    rc, _, err = run(
        capsys,
        "segment",
        str(walker),
        "--method",
        "re-uneqgr",
        "--frames",
        "5:9",
        "-o",
        str(tmp_path / "re"),
        "--no-masks",
    )
    assert rc == 0, err
    rows = (tmp_path / "re" / "frames.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [5, 6, 7, 8]
    assert all(r.split(",")[1] for r in rows)  # a threshold per frame


def test_track_re_sptmp(tmp_path, capsys):
    from granvid.synth import make_scene

    s = make_scene("single", frames=150, seed=0)  # 2.3 px/frame
    s.write(tmp_path / "slow")
    gt = tmp_path / "slow" / "groundtruth_rect.txt"
    gt.write_text(
        "".join(
            "{:g},{:g},{:g},{:g}\n".format(
                r[0]["visible"][0] + 1, r[0]["visible"][1] + 1, *r[0]["visible"][2:]
            )
            for r in s.records[:60]
        )
    )
    rc, text, err = run(
        capsys,
        "track",
        str(tmp_path / "slow"),
        "--init-gt",
        str(gt),
        "--gt",
        str(gt),
        "--frames",
        "10:60",
        "-o",
        str(tmp_path / "t"),
    )
    assert rc == 0, err
    summ = json.loads((tmp_path / "t" / "summary.json").read_text())
    assert summ["frames"] == 50 and summ["mean_iou"] > 0.5 and summ["tracks"] == 1
    lines = (tmp_path / "t" / "tracks.txt").read_text().splitlines()
    assert len(lines) == 50 and lines[0].startswith("11,1,")


def test_track_bad_input(walker, tmp_path, capsys):
    gt = walker / "groundtruth_rect.txt"
    short = tmp_path / "short.txt"
    short.write_text("\n".join(gt.read_text().splitlines()[:10]) + "\n")
    rc, _, err = run(
        capsys,
        "track",
        str(walker),
        "--init-gt",
        str(gt),
        "--gt",
        str(short),
        "-o",
        str(tmp_path / "a"),
    )
    # ground truth shorter than the video: said before tracking, the boxed frames evaluated
    assert rc == 0 and "has 10 boxes but the video runs to frame" in err, err
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["evaluated_frames"] == 10 and 0 <= s["mean_iou"] <= 1
    long = tmp_path / "long.txt"
    long.write_text(gt.read_text() * 2)
    rc, _, err = run(capsys, "track", str(walker), "--init-gt", str(gt), "--gt", str(long),
                     "--frames", "0:20", "-o", str(tmp_path / "l"))  # fmt: skip
    assert rc == 0 and "the run covered frames up to 19 only" in err, err
    # a reused output folder is refused, --force replaces the earlier run's files
    rc, _, err = run(capsys, "track", str(walker), "--init-gt", str(gt), "-o", str(tmp_path / "a"))
    assert rc == 2 and "holds another run's results" in err and "--force" in err
    rc, _, err = run(capsys, "track", str(walker), "--init-gt", str(gt), "-o", str(tmp_path / "a"),
                     "--force", "--format", "json")  # fmt: skip
    assert rc == 0, err
    assert not any((tmp_path / "a" / n).exists() for n in ("tracks.txt", "otb.json"))
    assert (tmp_path / "a" / "tracks.jsonl").exists()
    rc, _, err = run(capsys, "track", str(walker), "--init-box", "1,2,3", "-o", str(tmp_path))
    assert rc == 2 and "4 numbers" in err
    # no method and no box: every moving object, unsupervised (nrft), not a failure for a box
    rc, _, err = run(capsys, "track", str(walker), "-o", str(tmp_path / "n"))
    assert rc == 0, err
    assert json.loads((tmp_path / "n" / "summary.json").read_text())["method"] == "nrft"
    rc, _, err = run(capsys, "track", str(walker), "--method", "re-sptmp", "-o", str(tmp_path))
    assert rc == 2 and "starts from a box" in err
    both = ("--init-box", "1,2,3,4", "--init-gt", str(gt))
    rc, _, err = run(capsys, "track", str(walker), *both, "-o", str(tmp_path))
    assert rc == 2 and "exactly one of" in err
    rc, _, err = run(
        capsys, "track", str(walker), "--init-box", "900,900,5,5", "-o", str(tmp_path / "b")
    )
    assert rc == 2 and "outside" in err


@pytest.mark.parametrize("method", ["nrft", "mog2-norfair"])
def test_track_unsupervised_with_mot_ground_truth(tmp_path, capsys, method):
    from granvid.synth import make_scene

    make_scene("occlusion", frames=90, seed=1).write(tmp_path / "occ")
    gt = tmp_path / "occ" / "gt" / "gt.txt"
    out = tmp_path / method

    def track(*extra, to=out):
        return run(
            capsys, "track", str(tmp_path / "occ"), "--method", method, *extra, "-o", str(to)
        )

    rc, _, err = track("--gt", str(gt), "--format", "mot")
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert {"MOTA", "IDF1", "IDSW", "HOTA", "tracks", "fps"} <= set(s)
    assert s["tracks"] >= 1 and s["MOTA"] > 0.3
    assert s["primed_frames"] == 60  # the background models start from the first 60 frames
    rc, _, err = track("--prime", "0", to=tmp_path / "unprimed")
    assert rc == 0, err
    assert json.loads((tmp_path / "unprimed" / "summary.json").read_text())["primed_frames"] == 0
    rc, _, err = track("--prime", "-3", to=tmp_path / "bad")
    assert rc == 2 and "--prime" in err
    m = json.loads((out / "mot.json").read_text())
    assert m["GT"] > 0
    # --backfill: the track file and the measures hold each track from where it was first
    # seen (the confirmation delay's frames written when it is confirmed); --no-backfill: from
    # its confirmation on; by default NRFT's are backfilled, the baselines' not
    assert (s["backfilled"] > 0) == (method == "nrft")
    for flag in ("--backfill", "--no-backfill"):
        rc, _, err = track("--gt", str(gt), flag, to=tmp_path / flag)
        assert rc == 0, err
    early, late = (json.loads((tmp_path / f / "summary.json").read_text())
                   for f in ("--backfill", "--no-backfill"))  # fmt: skip
    assert late["backfilled"] == 0 < early["backfilled"] and late["tracks"] == early["tracks"]
    rows = [
        (tmp_path / f / "tracks.txt").read_text().splitlines()
        for f in ("--backfill", "--no-backfill")
    ]
    assert len(rows[0]) - len(rows[1]) == early["backfilled"] and set(rows[1]) < set(rows[0])
    fn = [json.loads((tmp_path / f / "mot.json").read_text())["FN"]
          for f in ("--backfill", "--no-backfill")]  # fmt: skip
    assert fn[0] < fn[1]  # the objects' first frames are covered
    # every other frame read (--step 2): rows only for the frames read, none interpolated
    rc, _, err = track("--backfill", "--step", "2", to=tmp_path / "step")
    assert rc == 0, err
    rows = (tmp_path / "step" / "tracks.txt").read_text().splitlines()
    assert rows and {int(r.split(",")[0]) % 2 for r in rows} == {1}  # 0-based 0, 2, … 1-based
    rc, _, err = track("--init-box", "1,2,3,4")
    assert rc == 2 and "unsupervised" in err
    if method == "nrft":  # config fields from the command line, recorded in the summary
        rc, _, err = track("--preset", "crowd", "--param", "join=9", to=tmp_path / "p")
        assert rc == 0, err
        cfg = json.loads((tmp_path / "p" / "summary.json").read_text())["config"]
        assert cfg["join"] == 9 and cfg["object_map"] == "lower" and cfg["thr"] == 15.0
        for bad, needle in ((["--param", "nope=1"], "KEY one of"), (["--param", "P=x"], "int")):
            rc, _, err = track(*bad)
            assert rc == 2 and needle in err
    else:
        rc, _, err = track("--param", "P=3")  # a baseline has its own parameters, named
        assert rc == 2 and "min_area" in err
        rc, _, err = track("--param", "min_area=60", to=tmp_path / "p")
        assert rc == 0, err


def test_files_hold_the_sources_pixels_whatever_the_height(tmp_path, capsys):
    """Tracks made at ``--height 120`` from a 320×240 video are written in the video's own
    pixels: ``granvid evaluate`` against its ground truth gives what ``track --gt`` measured,
    ``trust --height 120`` reads them back onto its frames, and ``conceptualize`` writes its
    objects' and events' boxes the same way."""
    import csv

    from granvid.synth import make_scene

    make_scene("occlusion", frames=90, seed=1).write(tmp_path / "occ")
    gt = str(tmp_path / "occ" / "gt" / "gt.txt")
    a, j = tmp_path / "a", tmp_path / "j"
    argv = ("track", str(tmp_path / "occ"), "--method", "nrft", "--height", "120")
    assert run(capsys, *argv, "--gt", gt, "-o", str(a))[0] == 0
    assert (
        run(capsys, "evaluate", "--gt", gt, "--pred", str(a / "tracks.txt"), "-o", str(j))[0] == 0
    )
    made, again = (json.loads((d / "summary.json").read_text()) for d in (a, j))
    assert made["size"] == [160, 120] and made["MOTA"] > 0.5
    assert again["MOTA"] == pytest.approx(made["MOTA"]) and again["IDF1"] == pytest.approx(
        made["IDF1"]
    )
    assert run(capsys, *argv, "--format", "json", "-o", str(j / "json"))[0] == 0
    first = json.loads((j / "json" / "tracks.jsonl").read_text().splitlines()[0])
    row = (a / "tracks.txt").read_text().splitlines()[0].split(",")
    assert [float(v) for v in row[2:6]] == pytest.approx(
        [first["box"][0] + 1, first["box"][1] + 1, *first["box"][2:]], abs=0.01
    )
    # trust at the processing height reads them back onto its frames: every box seen in the
    # frame before is scored (read as processing pixels, those right of x = 160 fall outside)
    rc, _, err = run(
        capsys, "trust", str(tmp_path / "occ"), "--tracks", str(a / "tracks.txt"),
        "--height", "120", "-o", str(tmp_path / "t"),
    )  # fmt: skip
    assert rc == 0, err
    seen = {(int(r[0]), int(r[1])) for r in (x.split(",") for x in (a / "tracks.txt").open())}
    scored = list(csv.DictReader(open(tmp_path / "t" / "trust.csv")))
    assert len(scored) == sum((f - 1, i) in seen for f, i in seen) > 40
    assert all(r["k"] for r in scored)
    # with --support its segmenter is primed by the file's first frames, as the trackers are;
    # without, there is nothing to prime
    assert json.loads((tmp_path / "t" / "summary.json").read_text())["primed_frames"] == 0
    rc, _, err = run(
        capsys, "trust", str(tmp_path / "occ"), "--tracks", str(a / "tracks.txt"),
        "--height", "120", "--support", "--prime", "20", "-o", str(tmp_path / "ts"),
    )  # fmt: skip
    assert rc == 0, err
    assert json.loads((tmp_path / "ts" / "summary.json").read_text())["primed_frames"] == 20
    rc, _, err = run(
        capsys, "conceptualize", str(tmp_path / "occ"), "--height", "120", "-o", str(tmp_path / "c")
    )
    assert rc == 0, err
    rows = list(csv.DictReader(open(tmp_path / "c" / "objects.csv")))
    right = max(float(r["x"]) + float(r["w"]) for r in rows)
    assert 160 < right <= 320  # beyond the 160 px processing width: the source's pixels


def test_track_too_few_frames_and_broken_stream(tmp_path, capsys):
    from granvid.synth import make_scene

    make_scene("single", frames=3, seed=0).write(tmp_path / "short")
    rc, out, err = run(
        capsys, "track", str(tmp_path / "short"), "--method", "nrft", "-o", str(tmp_path / "a")
    )
    assert rc == 0 and "needs at least" in err
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["frames"] == 3 and s["tracks"] == 0
    # a stream that breaks mid-way: the error is one line, the frames before it are kept
    make_scene("single", frames=12, seed=0).write(tmp_path / "broken")
    (tmp_path / "broken" / "img1" / "000008.png").write_bytes(b"not a png")
    rc, _, err = run(
        capsys, "track", str(tmp_path / "broken"), "--method", "nrft", "-o", str(tmp_path / "b")
    )
    assert rc == 1 and "000008.png" in err and len(err.strip().splitlines()) == 1
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert s["frames"] == 7


def test_track_says_why_nrft_confirmed_nothing(tmp_path, capsys):
    """A square jumping at random is a noise mover (|ℵ_V| = 1): NRFT sees its regions but
    confirms no track, and says so instead of ending silently with an empty result."""
    import cv2

    rng = np.random.default_rng(0)
    (tmp_path / "jitter").mkdir()
    for t in range(20):
        img = np.full((96, 128, 3), 90, np.uint8)
        x, y = 50 + rng.integers(-8, 9), 40 + rng.integers(-8, 9)
        img[y : y + 14, x : x + 14] = (40, 40, 220)
        cv2.imwrite(str(tmp_path / "jitter" / f"{t:04d}.png"), img)
    argv = ("track", str(tmp_path / "jitter"), "--method", "nrft", "-o", str(tmp_path / "a"))
    rc, out, err = run(capsys, *argv)  # the default preset, granular
    assert rc == 0 and "0 track ids" in out
    # (19 of 20 with the background started from the 20 frames' median, ``--prime``)
    assert "moving regions in 19 of 20 frames but confirmed no track" in err
    assert "try --preset crowd" in err
    # the jumping square is a noise mover for every preset; each note names the next to try
    for preset, hint in (("book", "try --preset granular (the default)"), ("crowd", None)):
        rc, _, err = run(capsys, *argv, "--preset", preset, "--force")
        assert rc == 0 and "confirmed no track" in err
        assert hint in err if hint else "try --preset" not in err
    # a real mover is confirmed: no note
    from granvid.synth import make_scene

    make_scene("single", frames=40, seed=0).write(tmp_path / "walker")
    rc, out, err = run(
        capsys, "track", str(tmp_path / "walker"), "--method", "nrft", "-o", str(tmp_path / "b")
    )
    assert rc == 0 and "1 track ids" in out and "note" not in err


def test_trust_scores_tracks_and_flags_a_bad_one(tmp_path, capsys):
    from granvid.synth import make_scene

    s = make_scene("single", frames=150, seed=0)
    s.write(tmp_path / "w")
    rows = []
    for t in range(20, 40):
        x, y, w, h = s.records[t][0]["visible"]
        if t == 30:  # one frame where the "tracker" jumps onto the background
            x += 60
        rows.append(f"{t + 1},1,{x + 1},{y + 1},{w},{h},1,-1,-1,-1")
    (tmp_path / "t.txt").write_text("\n".join(rows) + "\n")
    rc, _, err = run(
        capsys,
        "trust",
        str(tmp_path / "w"),
        "--tracks",
        str(tmp_path / "t.txt"),
        "-o",
        str(tmp_path / "o"),
    )
    assert rc == 0, err
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    # the jump is flagged at once or one frame later (k and f ask whether the region's colours
    # are explained by the model, and a box around a walker holds background colours too)
    flagged = set(summ["flagged_frames"])
    assert flagged & {30, 31} and flagged <= {30, 31}
    assert (tmp_path / "o" / "trust.png").stat().st_size > 1000


def test_evaluate_mot_otb_and_masks(tmp_path, capsys):
    from tests.conftest import data_path

    ref = data_path("motmetrics_reference", "TUD-Campus")
    rc, text, err = run(
        capsys,
        "evaluate",
        "--gt",
        str(ref / "gt.txt"),
        "--pred",
        str(ref / "test.txt"),
        "-o",
        str(tmp_path / "mot"),
    )
    assert rc == 0, err
    s = json.loads((tmp_path / "mot" / "summary.json").read_text())
    assert s["MOTA"] == pytest.approx(0.526462, abs=1e-6)
    assert s["IDF1"] == pytest.approx(0.557659, abs=1e-6) and "HOTA" in s
    # OTB: MEEM's Crossing result against its ground truth
    res = json.loads(data_path("otb", "results", "OPE", "MEEM", "Crossing.json").read_text())
    pred = tmp_path / "meem.txt"
    pred.write_text("".join(",".join(str(v) for v in r) + "\n" for r in res[0]["res"]))
    gt = data_path("otb", "data", "Crossing", "groundtruth_rect.txt")
    rc, _, err = run(
        capsys,
        "evaluate",
        "--format",
        "otb",
        "--gt",
        str(gt),
        "--pred",
        str(pred),
        "-o",
        str(tmp_path / "otb"),
    )
    assert rc == 0, err
    s = json.loads((tmp_path / "otb" / "summary.json").read_text())
    assert s["mean_iou"] == pytest.approx(0.7118515796735326, abs=1e-9)
    # masks: segment a synthetic scene, then evaluate the written masks
    from granvid.synth import make_scene

    make_scene("single", frames=30, seed=0).write(tmp_path / "w")
    rc, _, err = run(
        capsys,
        "segment",
        str(tmp_path / "w"),
        "--method",
        "mog2",
        "--gt",
        str(tmp_path / "w"),
        "-o",
        str(tmp_path / "seg"),
    )
    assert rc == 0, err
    rc, _, err = run(
        capsys,
        "evaluate",
        "--format",
        "masks",
        "--gt",
        str(tmp_path / "w"),
        "--pred",
        str(tmp_path / "seg" / "masks"),
        "-o",
        str(tmp_path / "m"),
    )
    assert rc == 0, err
    seg = json.loads((tmp_path / "seg" / "summary.json").read_text())
    ev = json.loads((tmp_path / "m" / "summary.json").read_text())
    assert ev["frames"] == 30 and ev["F"] == pytest.approx(seg["F"], abs=1e-6)
    # bad input: a MOT file given as OTB names the line
    rc, _, err = run(
        capsys, "evaluate", "--format", "otb", "--gt", str(gt), "--pred", str(ref / "test.txt")
    )
    assert rc == 1 and "test.txt:1:" in err


def test_compare_writes_the_trust_table(tmp_path, capsys):
    from granvid.synth import make_scene

    make_scene("occlusion", frames=60, seed=1).write(tmp_path / "occ")
    gt = tmp_path / "occ" / "gt" / "gt.txt"
    rc, text, err = run(
        capsys,
        "compare",
        str(tmp_path / "occ"),
        "--methods",
        "nrft,mog2-norfair",
        "--gt",
        str(gt),
        "-o",
        str(tmp_path / "c"),
    )
    assert rc == 0, err
    table = (tmp_path / "c" / "trust.md").read_text()
    assert "| nrft |" in table and "| mog2-norfair |" in table and "MOTA" in table
    assert (tmp_path / "c" / "nrft" / "tracks.txt").exists()
    # --support adds the mean s (the share of each box the granular foreground finds moving)
    rc, _, err = run(capsys, "compare", str(tmp_path / "occ"), "--methods", "mog2-norfair",
                     "--support", "-o", str(tmp_path / "s"))  # fmt: skip
    assert rc == 0, err
    import csv

    (row,) = csv.DictReader((tmp_path / "s" / "trust.csv").open())
    assert 0.2 < float(row["s"]) <= 1  # the tracks sit on the moving walker
    rows = list(csv.DictReader((tmp_path / "s" / "mog2-norfair" / "trust.csv").open()))
    assert rows and "s" in rows[0]
    rc, _, err = run(
        capsys, "compare", str(tmp_path / "occ"), "--methods", "kalman", "-o", str(tmp_path / "d")
    )
    assert rc == 2 and "--methods" in err


def test_trust_with_depth_adds_ed_and_aleph(tmp_path, capsys):
    import csv

    from granvid.synth import make_scene

    s = make_scene("single", frames=30, seed=0)
    s.write(tmp_path / "w")
    good, bad = [], []
    for t in range(10, 20):
        x, y, w, h = s.records[t][0]["amodal"]
        good.append(f"{t + 1},1,{x + 1},{y + 1},{w},{h},1,-1,-1,-1")
        bad.append(f"{t + 1},1,{x + 61},{y + 1},{w},{h},1,-1,-1,-1")  # on the background
    eds = {}
    for name, rows in (("good", good), ("bad", bad)):
        (tmp_path / f"{name}.txt").write_text("\n".join(rows) + "\n")
        rc, _, err = run(
            capsys,
            "trust",
            str(tmp_path / "w" / "img1"),
            "--depth",
            str(tmp_path / "w" / "depth"),
            "--tracks",
            str(tmp_path / f"{name}.txt"),
            "-o",
            str(tmp_path / name),
        )
        assert rc == 0, err
        fr = list(csv.DictReader(open(tmp_path / name / "frames.csv")))
        assert fr and {"ed", "aleph_i"} <= set(fr[0])
        eds[name] = np.mean([float(r["ed"]) for r in fr])
    # a box on the walker has its edges on the depth discontinuity; one on the floor does not
    assert eds["good"] < eds["bad"]


def test_track_self_correct_flag(tmp_path, capsys):
    from granvid.synth import make_scene

    s = make_scene("single", frames=12, seed=0)
    s.write(tmp_path / "w")
    x, y, w, h = s.records[0][0]["visible"]
    box = f"{x},{y},{w},{h}"
    src = str(tmp_path / "w")
    rc, _, err = run(
        capsys, "track", src, "--init-box", box, "--self-correct", "0", "-o", str(tmp_path / "a")
    )
    assert rc == 0, err
    assert len((tmp_path / "a" / "tracks.txt").read_text().splitlines()) == 12
    rc, _, err = run(
        capsys, "track", src, "--method", "nrft", "--self-correct", "0.5", "-o", str(tmp_path / "b")
    )
    assert rc == 2 and "re-sptmp only" in err
    # the book's steps as printed, recorded in the summary; presets belong to their method
    rc, _, err = run(
        capsys, "track", src, "--init-box", box, "--preset", "literal", "-o", str(tmp_path / "c")
    )
    assert rc == 0, err
    cfg = json.loads((tmp_path / "c" / "summary.json").read_text())["config"]
    assert cfg["motion"] == "none" and cfg["temporal"] == "tpe" and cfg["trim"] == 0.0
    rc, _, err = run(capsys, "track", src, "--method", "nrft", "--preset", "literal", "-o", "x")
    assert rc == 2 and "does not apply to nrft (its presets: book, granular, crowd)" in err
    rc, _, err = run(capsys, "track", src, "--init-box", box, "--preset", "crowd", "-o", "x")
    assert rc == 2 and "does not apply to re-sptmp (its presets: book, literal)" in err


def test_conceptualize_writes_events_highlights_and_report(tmp_path, capsys):
    import csv

    from granvid.synth import make_scene

    scene = make_scene("stop-go", frames=110, seed=0)
    scene.write(tmp_path / "s")
    labelled = [e["frame"] for e in scene.sudden_events]
    out = tmp_path / "c"
    rc, text, err = run(
        capsys, "conceptualize", str(tmp_path / "s"), "-o", str(out), "--save-video", "--report"
    )
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["frames"] == 110 and s["events"] == 2
    assert s["object_events"] is None  # motion granules: no object life-cycle events
    assert [abs(a - b) <= 2 for a, b in zip(s["event_frames"], labelled)] == [True, True]
    assert 0 < s["reduction"] < 1 and s["highlights"] >= 1 and s["fps"] > 0
    rows = list(csv.DictReader(open(out / "highlights.csv")))
    assert len(rows) == s["highlights"] and rows[0]["timecode"].startswith("00:00:0")
    assert (out / rows[0]["file"]).stat().st_size > 1000
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert [e["type"] for e in events].count("new") == 2
    assert {"ContMov", "RndMov", "SuddChng", "max_me"} <= set(
        next(csv.DictReader(open(out / "frames.csv")))
    )
    assert (out / "concept.mp4").stat().st_size > 1000
    assert "Reduction (book Table 7.4)" in (out / "report.html").read_text()


def test_conceptualize_objects_from_tracks(tmp_path, capsys):
    """``--objects tracks``: the conceptualizer classes NRFT's tracks; the stop-go walker's stop
    and start are the two events, and a tracker that needs a box is refused in one line."""
    from granvid.synth import make_scene

    scene = make_scene("stop-go", frames=110, seed=0)
    scene.write(tmp_path / "s")
    labelled = [e["frame"] for e in scene.sudden_events]
    out = tmp_path / "c"
    rc, text, err = run(capsys, "conceptualize", str(tmp_path / "s"), "-o", str(out),
                        "--objects", "tracks")  # fmt: skip
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["events"] == 2, s["event_frames"]
    assert [abs(a - b) <= 2 for a, b in zip(s["event_frames"], labelled)] == [True, True]
    # the walker, walking in at the left edge from frame 0 and out at the right, is one object:
    # new at the start, end within 5 frames of the last frame a quarter of him is in view
    last = max(t for t, rs in enumerate(scene.records) if any(r["visibility"] >= 0.25 for r in rs))
    assert s["object_events"] == {"new": 1, "end": 1}, s["object_event_frames"]
    assert s["object_event_frames"]["new"][0] <= 6
    assert abs(s["object_event_frames"]["end"][0] - last) <= 5, (s["object_event_frames"], last)
    lines = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    obj = [x for x in lines if x["label"] == "object"]
    assert [(x["type"], x["cause"]) for x in obj] == [("new", "entered"), ("end", "left")]
    assert obj[0]["event_id"] == obj[1]["event_id"] and obj[0]["box"] is not None
    assert all(x["label"] == "sudden-change" for x in lines if x not in obj)
    rc, _, err = run(capsys, "conceptualize", str(tmp_path / "s"), "-o", str(tmp_path / "d"),
                     "--objects", "tracks", "--tracker", "kcf")  # fmt: skip
    assert rc != 0 and "needs a first box" in err and len(err.strip().splitlines()) == 1


def test_analyze_objects_from_its_own_tracks(tmp_path, capsys):
    """``analyze --objects tracks``: the run's NRFT tracks are what is conceptualized; the
    ``appear`` scene's three walkers and car come as three new events (the car and the second
    walker within 5 frames of entering) and the report lists them."""
    from granvid.synth import make_scene

    make_scene("appear", frames=100, seed=0).write(tmp_path / "s")
    out = tmp_path / "a"
    rc, text, err = run(capsys, "analyze", str(tmp_path / "s"), "-o", str(out), "--objects",
                        "tracks", "--no-video", "--report")  # fmt: skip
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    new = s["object_event_frames"]["new"]
    assert s["object_events"]["new"] == 3 and s["tracks"] == 3, s["object_event_frames"]
    assert abs(new[1] - 25) <= 5 and abs(new[2] - 50) <= 5, new
    assert "Objects coming and going" in (out / "report.html").read_text()


def test_conceptualize_single_frame_and_still_video(tmp_path, capsys):
    import cv2

    d = tmp_path / "still"
    d.mkdir()
    for i in range(6):
        cv2.imwrite(str(d / f"{i:03d}.png"), np.full((60, 80, 3), 100, np.uint8))
    rc, _, err = run(capsys, "conceptualize", str(d), "-o", str(tmp_path / "a"), "--report")
    assert rc == 0, err
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["events"] == 0 and s["highlights"] == 0 and s["reduction"] == 1.0
    one = tmp_path / "one"
    one.mkdir()
    cv2.imwrite(str(one / "000.png"), np.full((60, 80, 3), 100, np.uint8))
    rc, _, err = run(capsys, "conceptualize", str(one), "-o", str(tmp_path / "b"))
    assert rc == 0 and "need at least 4" in err


def test_watch_cli_replays_a_file_and_rejects_bad_input(tmp_path, capsys):
    from granvid.synth import make_scene
    from granvid.synth.overlay import write_videos

    scene = make_scene("stop-go", frames=100, seed=0)
    scene.write(tmp_path / "s")
    write_videos(scene, tmp_path / "s")
    out = tmp_path / "w"
    # every frame: on a loaded machine a real-time replay drops frames, the stop's among them
    rc, text, err = run(
        capsys, "watch", str(tmp_path / "s" / "video.mp4"), "--speed", "4", "--gpio-pin", "18",
        "--jsonl", str(tmp_path / "ev.jsonl"), "-o", str(out), "--every-frame",
    )  # fmt: skip
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["events"] >= 1 and s["frames"] + s["dropped"] == 100
    assert {"alert_p50", "alert_p95"} <= set(s["latency_ms"]) and s["cpu_share"] > 0
    lines = [json.loads(x) for x in (tmp_path / "ev.jsonl").read_text().splitlines()]
    new = [e["label"] for e in lines if e["type"] == "new"]  # tracked objects by default
    assert new.count("sudden-change") == s["events"] and new.count("object") >= 1
    # no such camera: retried forever by default (it may come up); --reconnect-max 0 gives up
    rc, _, err = run(capsys, "watch", "9", "--reconnect-max", "0")
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "gave up" in err
    rc, _, err = run(capsys, "watch", str(tmp_path / "s" / "video.mp4"), "--mqtt", "mqtt://u:pw@h")
    assert rc == 2 and "password" in err
    rc, _, err = run(capsys, "watch")
    assert rc == 2 and "SOURCE" in err


def test_watch_with_objects_from_tracks(tmp_path, capsys):
    """``watch --objects tracks --every-frame`` (the default objects): the live runner classes
    NRFT's tracks and raises the stop-go walker's stop and start (as ``conceptualize --objects
    tracks`` does), also with the book's reading (``--preset book``); ``--tracker`` or
    ``--preset`` with ``--objects motion`` is refused."""
    from granvid.synth import make_scene

    scene = make_scene("stop-go", frames=110, seed=0)
    scene.write(tmp_path / "s")
    labelled = [e["frame"] for e in scene.sudden_events]
    out = tmp_path / "w"
    rc, text, err = run(capsys, "watch", str(tmp_path / "s"), "--speed", "8", "--every-frame",
                        "--objects", "tracks", "-o", str(out))  # fmt: skip
    assert rc == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["frames"] == 110 and s["events"] == 2, s
    assert all(any(abs(e - f) <= 2 for e in s["event_frames"]) for f in labelled), s
    assert s["object_events"] == {"new": 1, "end": 1}, s
    rc, _, err = run(capsys, "watch", str(tmp_path / "s"), "--speed", "8", "--every-frame",
                     "--preset", "book", "-o", str(tmp_path / "wb"))  # fmt: skip
    s = json.loads((tmp_path / "wb" / "summary.json").read_text())
    assert rc == 0 and s["events"] == 2, (err, s)
    for flag in (("--tracker", "nrft"), ("--preset", "book")):
        rc, _, err = run(capsys, "watch", str(tmp_path / "s"), "--objects", "motion", *flag)
        assert rc == 2 and "needs --objects tracks" in err


def test_track_notices_a_moving_camera_and_stabilizes_on_request(tmp_path, capsys):
    """A panning camera is reported (stderr note, ``camera_motion_frames``); ``--stabilize``
    registers the frames, and the walker is then followed in the video's own pixels."""
    from granvid.synth import make_scene
    from granvid.types import Box

    s = make_scene("single+pan", frames=90, seed=1)
    s.write(tmp_path / "pan")
    k = next(i for i, r in enumerate(s.records) if r and r[0]["visibility"] >= 0.9)
    x, y, w, h = s.records[k][0]["visible"]
    argv = ("track", str(tmp_path / "pan"), "--frames", f"{k}:", "--init-box", f"{x},{y},{w},{h}")
    rc, _, err = run(capsys, *argv, "-o", str(tmp_path / "a"))
    assert rc == 0 and "the camera moves in" in err and "--stabilize" in err
    rc, _, err = run(capsys, *argv, "--stabilize", "-o", str(tmp_path / "b"))
    assert rc == 0 and "camera moves" not in err
    summ = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summ["stabilized"] and len(summ["camera_motion_frames"]) >= 0.9 * (90 - k)
    rows = [line.split(",") for line in (tmp_path / "b" / "tracks.txt").read_text().splitlines()]
    ious = [
        Box(float(r[2]) - 1, float(r[3]) - 1, float(r[4]), float(r[5])).iou(
            Box(*s.records[int(r[0]) - 1][0]["amodal"])
        )
        for r in rows
        if s.records[int(r[0]) - 1] and s.records[int(r[0]) - 1][0]["visibility"] > 0.5
    ]
    assert np.mean(ious) >= 0.6
    # a static camera gets no note and an empty list
    make_scene("single", frames=30, seed=1).write(tmp_path / "still")
    rc, _, err = run(capsys, "track", str(tmp_path / "still"), "-o", str(tmp_path / "c"))
    assert rc == 0 and "camera moves" not in err
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["camera_motion_frames"] == []


def test_track_says_when_nothing_moves(tmp_path, capsys):
    import cv2

    still = tmp_path / "still"
    still.mkdir()
    img = np.random.default_rng(0).integers(0, 255, (120, 160, 3)).astype(np.uint8)
    for i in range(12):
        cv2.imwrite(str(still / f"{i:04d}.png"), img)
    for method in ("nrft", "granular-norfair"):
        rc, _, err = run(
            capsys, "track", str(still), "--method", method, "-o", str(tmp_path / method)
        )
        assert rc == 0 and "nothing moves in the 12 frames" in err
        assert json.loads((tmp_path / method / "summary.json").read_text())["tracks"] == 0


def test_track_gives_the_same_result_whatever_the_input_size(tmp_path, capsys):
    """The same scene as 320×240 and as 640×480 frames: ``track`` processes both at its default
    240 px, so the two runs agree (and both files hold boxes in their own video's pixels)."""
    import cv2

    from granvid.synth import make_scene

    s = make_scene("occlusion", frames=90, seed=1)
    small = s.write(tmp_path / "small")
    big = tmp_path / "big"
    (big / "img1").mkdir(parents=True)
    (big / "gt").mkdir()
    for p in sorted((small / "img1").iterdir()):
        img = cv2.imread(str(p))
        cv2.imwrite(
            str(big / "img1" / p.name), cv2.resize(img, (640, 480), interpolation=cv2.INTER_CUBIC)
        )
    rows = []
    for line in (small / "gt" / "gt.txt").read_text().splitlines():
        v = line.split(",")
        x, y, w, h = (float(a) for a in v[2:6])
        rows.append(
            ",".join(
                [
                    *v[:2],
                    f"{2 * (x - 1) + 1:g}",
                    f"{2 * (y - 1) + 1:g}",
                    f"{2 * w:g}",
                    f"{2 * h:g}",
                    *v[6:],
                ]
            )
        )
    (big / "gt" / "gt.txt").write_text("\n".join(rows) + "\n")
    out = {}
    for name, root in (("small", small), ("big", big)):
        rc, _, err = run(
            capsys,
            "track",
            str(root / "img1"),
            "--gt",
            str(root / "gt" / "gt.txt"),
            "-o",
            str(tmp_path / f"o{name}"),
        )
        assert rc == 0, err
        out[name] = json.loads((tmp_path / f"o{name}" / "summary.json").read_text())
    assert out["small"]["size"] == out["big"]["size"] == [320, 240]
    assert out["small"]["MOTA"] > 0.5
    assert abs(out["small"]["MOTA"] - out["big"]["MOTA"]) <= 0.03
    assert abs(out["small"]["IDF1"] - out["big"]["IDF1"]) <= 0.03


def test_an_output_folder_that_cannot_be_made_is_one_line(tmp_path, capsys):
    make_scene_dir = tmp_path / "s"
    from granvid.synth import make_scene

    make_scene("single", frames=6, seed=0).write(make_scene_dir)
    afile = tmp_path / "afile"
    afile.write_text("x")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    cases = [(afile, "exists and is not a folder"), (afile / "sub", "Not a directory")]
    if os.geteuid() != 0:  # root writes anywhere
        cases.append((ro / "x", "Permission denied"))
    for out, why in cases:  # checked before any frame is read, whatever the verb
        for verb in ("track", "segment", "analyze", "conceptualize"):
            rc, _, err = run(capsys, verb, str(make_scene_dir), "-o", str(out))
            assert rc == 2 and why in err and str(out) in err, err
            assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.slow
def test_sigterm_ends_an_offline_run_with_its_partial_results(tmp_path):
    """``kill`` (SIGTERM) is handled like Ctrl-C: the frames done are kept and summary.json says
    ``interrupted``; exit status 143 (128 + SIGTERM). hog-norfair is slow enough (≈ 0.5 s a
    frame) that the signal always lands mid-run."""
    import signal
    import time

    from granvid.synth import make_scene

    make_scene("single", frames=40, seed=0).write(tmp_path / "s")
    out = tmp_path / "o"
    p = subprocess.Popen(
        [sys.executable, "-m", "granvid", "track", str(tmp_path / "s"), "--method", "hog-norfair",
         "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    rows = out / "frames.csv"
    end = time.monotonic() + 120
    while time.monotonic() < end and not (rows.exists() and len(rows.read_text().splitlines()) > 3):
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err.decode()
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True and 3 <= s["frames"] < 40
    assert len((out / "frames.csv").read_text().splitlines()) == s["frames"] + 1


def test_an_impossible_height_is_one_line(tmp_path, capsys):
    from granvid.synth import make_scene

    make_scene("single", frames=4, seed=0).write(tmp_path / "s")
    rc, _, err = run(
        capsys, "track", str(tmp_path / "s"), "--height", "100000", "-o", str(tmp_path / "o")
    )
    assert rc == 2 and "height must be 1..4320" in err


def test_a_video_cut_short_is_reported_as_truncated(tmp_path, capsys):
    """A video whose file ends early (bytes lost) gives fewer frames than its container says:
    a warning with both counts and ``truncated`` in summary.json, not a silent success."""
    from granvid.synth import make_scene
    from granvid.synth.overlay import write_videos

    s = make_scene("single", frames=60, seed=0)
    s.write(tmp_path / "s")
    write_videos(s, tmp_path / "s")
    data = (tmp_path / "s" / "video.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(data[: len(data) // 2])
    rc, _, err = run(capsys, "track", str(tmp_path / "cut.mp4"), "-o", str(tmp_path / "o"))
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert rc == 0 and summ["truncated"] is True and summ["frames"] < summ["frames_expected"]
    assert f"{summ['frames']} of the {summ['frames_expected']} frames" in err
    rc, _, err = run(capsys, "track", str(tmp_path / "s" / "video.mp4"), "-o", str(tmp_path / "w"))
    assert rc == 0 and "truncated" not in json.loads((tmp_path / "w" / "summary.json").read_text())


def test_every_option_is_explained_with_its_default():
    """``granvid VERB --help`` explains every option and shows each default."""
    import argparse

    from granvid.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for verb, p in sub.choices.items():
        text = p.format_help()
        for a in p._actions:
            if a.help == argparse.SUPPRESS or isinstance(a, argparse._HelpAction):
                continue
            assert a.help, f"granvid {verb} {a.option_strings or a.dest}: no help text"
            if a.option_strings and a.default not in (None, False):
                shown = str(a.default)
                assert shown in text, f"granvid {verb} {a.option_strings}: default {shown} hidden"


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["track", "{scene}", "--frames", "500:", "-o", "{out}"], "the frame range starts at 500"),
        (["segment", "{scene}", "--frames", "9:3", "-o", "{out}"], "stop (3) must be >= start"),
        (["watch", "{scene}", "--duration", "-1"], "--duration must be > 0"),
        (["trust", "{scene}", "--tracks", "{gt}", "--k-min", "-1", "-o", "{out}"], "--k-min"),
        (["synth", "{out}", "--length", "-3"], "--length must be >= 1"),
        (["watch", "{scene}", "--reconnect-max", "-2"], "--reconnect-max must be >= 0"),
    ],
)
def test_out_of_range_values_are_one_line(tmp_path, capsys, argv, needle):
    from granvid.synth import make_scene

    scene = tmp_path / "s"
    make_scene("single", frames=8, seed=0).write(scene)
    subst = {"scene": str(scene), "out": str(tmp_path / "o"), "gt": str(scene / "gt" / "gt.txt")}
    rc, _, err = run(capsys, *(a.format(**subst) for a in argv))
    assert rc == 2 and needle in err and err.count("\n") == 1, err
    assert not (tmp_path / "o" / "summary.json").exists()  # refused before any work


def test_a_run_that_fails_midway_keeps_its_frames_and_says_why(tmp_path, capsys):
    """Frames of another size halfway through a folder: one line, exit 1, and summary.json
    holds the frames done and the ``error`` line; the tracks of those frames are kept."""
    import cv2

    from granvid.synth import make_scene

    seq = tmp_path / "seq"
    make_scene("single", frames=12, seed=0).write(seq)
    cv2.imwrite(str(seq / "img1" / "000009.png"), np.zeros((50, 60, 3), np.uint8))
    rc, _, err = run(capsys, "track", str(seq), "-o", str(tmp_path / "t"))
    assert rc == 1 and "differs from the first frame" in err and err.count("\n") == 1, err
    s = json.loads((tmp_path / "t" / "summary.json").read_text())
    assert s["frames"] == 8 and "differs from the first frame" in s["error"]
    assert "truncated" not in s and (tmp_path / "t" / "tracks.txt").exists()
