"""``granvid batch``: many sources on a real Dask cluster (an embedded LocalCluster, and a
``dask scheduler`` with two ``dask worker`` processes started here)."""

import csv
import json
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from granvid.batch import expand_sources, output_names
from granvid.cli import main
from granvid.errors import SourceError

pytest.importorskip("distributed", reason="the batch extra (Dask distributed) is not installed")


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """Three generated scenes and one corrupt video in a folder."""
    from granvid.synth import make_scene

    d = tmp_path_factory.mktemp("batch") / "scenes"
    for i, sc in enumerate(("single", "appear", "occlusion")):
        make_scene(sc, frames=30, seed=i).write(d / sc)
    (d / "broken.mp4").write_bytes(b"this is not a video")
    return d


def _rows(out):
    return {Path(r["source"]).name: r for r in csv.DictReader((out / "batch.csv").open())}


def test_sources_from_a_folder_a_glob_a_list_and_names(scenes, tmp_path):
    names = ["appear", "broken.mp4", "occlusion", "single"]
    assert [Path(s).name for s in expand_sources(str(scenes))] == names
    assert [Path(s).name for s in expand_sources(str(scenes / "*.mp4"))] == ["broken.mp4"]
    assert expand_sources(str(scenes / "single")) == [str(scenes / "single")]  # frames + gt
    lst = tmp_path / "list.txt"
    lst.write_text(f"# two of them\n{scenes / 'single'}\n\n../{tmp_path.name}/x.mp4\n")
    assert expand_sources(str(lst)) == [str(scenes / "single"), str(tmp_path / ".." /
                                        tmp_path.name / "x.mp4")]  # fmt: skip
    assert output_names(["a/cam.mp4", "b/cam.mp4", "c/cam", "d.avi"]) == [
        "cam", "cam-2", "cam-3", "d"]  # fmt: skip
    with pytest.raises(SourceError, match="no source matches"):
        expand_sources(str(tmp_path / "nothing-*.mp4"))


@pytest.mark.slow
def test_batch_on_a_local_cluster_records_a_corrupt_file_and_resumes(scenes, tmp_path, capsys):
    out = tmp_path / "b"
    rc = main(["batch", str(scenes), "track", "--method", "mog2-norfair", "-o", str(out),
               "--workers", "2"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 1  # one source failed, the others went on
    rows = _rows(out)
    assert {k: r["status"] for k, r in rows.items()} == {
        "single": "ok", "appear": "ok", "occlusion": "ok", "broken.mp4": "failed"}  # fmt: skip
    assert "cannot decode video" in rows["broken.mp4"]["error"] and "\n" not in rows[
        "broken.mp4"]["error"]  # fmt: skip
    assert "broken.mp4" in err and "Traceback" not in err
    for name in ("single", "appear", "occlusion"):  # each source's usual files, its own folder
        s = json.loads((out / name / "summary.json").read_text())
        assert s["command"] == "track" and s["frames"] == 30 == int(rows[name]["frames"])
        assert (out / name / "tracks.txt").is_file()
    s = json.loads((out / "summary.json").read_text())
    assert (s["sources"], s["ok"], s["failed"], s["skipped"], s["frames"]) == (4, 3, 1, 0, 90)
    # --resume: the complete sources are skipped, the failed one is tried again
    before = {n: (out / n / "summary.json").stat().st_mtime_ns for n in ("single", "appear")}
    rc = main(["batch", str(scenes), "track", "--method", "mog2-norfair", "-o", str(out),
               "--workers", "2", "--resume"])  # fmt: skip
    assert rc == 1
    rows = _rows(out)
    assert [rows[n]["status"] for n in ("single", "appear", "occlusion", "broken.mp4")] == [
        "skipped", "skipped", "skipped", "failed"]  # fmt: skip
    assert before == {n: (out / n / "summary.json").stat().st_mtime_ns for n in before}
    assert json.loads((out / "summary.json").read_text())["skipped"] == 3


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_batch_on_a_dask_scheduler_with_two_workers(scenes, tmp_path, capsys):
    addr, procs = _cluster(_free_port(), [[], []])
    try:
        out = tmp_path / "s"
        rc = main(["batch", str(scenes / "s*"), "conceptualize", "-o", str(out),
                   "--scheduler", addr])  # fmt: skip
        assert rc == 0, capsys.readouterr().err
        rows = _rows(out)
        assert list(rows) == ["single"] and rows["single"]["status"] == "ok"
        assert json.loads((out / "summary.json").read_text())["scheduler"] == addr
        assert json.loads((out / "single" / "summary.json").read_text())["command"] == (
            "conceptualize")  # fmt: skip
    finally:
        _stop(procs)


def _stop(procs, grace=30.0):
    """Stop the cluster's processes, workers first: SIGTERM, then SIGKILL for any still alive
    after ``grace`` s (a worker's graceful close can outlast that on a loaded machine; the
    tests assert what the batch produced, not how fast Dask shuts down)."""
    for p in procs[::-1]:
        p.terminate()
    deadline = time.monotonic() + grace
    for p in procs[::-1]:
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _cluster(port, workers):
    """A ``dask scheduler`` and ``dask worker`` processes (``workers``: extra flags each) on
    loopback, started with Dask's own commands; returns them once every worker has joined."""
    from distributed import Client

    dask = shutil.which("dask", path=str(Path(sys.executable).parent))
    assert dask, "the dask command comes with distributed"
    addr = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]  # fmt: skip
    for flags in workers:
        procs.append(subprocess.Popen(
            [dask, "worker", addr, "--nthreads", "1", "--no-dashboard", *flags],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))  # fmt: skip
    deadline = time.monotonic() + 60
    while True:
        try:
            with Client(addr, timeout="2s") as c:
                c.wait_for_workers(len(workers), timeout=max(1.0, deadline - time.monotonic()))
            return addr, procs
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.5)


@pytest.mark.slow
def test_a_worker_killed_mid_run_loses_no_source(tmp_path, capsys):
    """Two workers each busy with a source; one is killed (SIGKILL, no nanny to bring it
    back): the scheduler runs its task again on the other worker, every source ends ``ok``
    once in batch.csv, with complete results."""
    import threading

    from granvid.synth import make_scene

    src = tmp_path / "videos"
    for i in range(4):
        make_scene("multi", frames=90, seed=i).write(src / f"cam{i}")
    addr, procs = _cluster(_free_port(), [["--no-nanny"], ["--no-nanny"]])
    out = tmp_path / "out"
    result = {}
    try:
        th = threading.Thread(
            target=lambda: result.update(
                rc=main(
                    [
                        "batch",
                        str(src),
                        "analyze",
                        "--no-video",
                        "-o",
                        str(out),
                        "--scheduler",
                        addr,
                    ]
                )
            )
        )
        th.start()
        started = lambda: [d for d in out.glob("cam*") if d.is_dir()]  # noqa: E731
        deadline = time.monotonic() + 120
        while len(started()) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(started()) >= 2, "both workers should have started a source"
        assert not any((d / "summary.json").exists() for d in started())  # mid-task
        procs[1].kill()
        th.join(600)
        assert result.get("rc") == 0, capsys.readouterr().err
    finally:
        _stop(procs)
    lines = list(csv.DictReader((out / "batch.csv").open()))
    assert sorted(Path(r["source"]).name for r in lines) == [f"cam{i}" for i in range(4)]
    assert {r["status"] for r in lines} == {"ok"}
    for i in range(4):
        s = json.loads((out / f"cam{i}" / "summary.json").read_text())
        assert s["command"] == "analyze" and s["frames"] == 90 and "error" not in s


def test_batch_bad_scheduler_and_options(scenes, tmp_path, capsys):
    rc = main(["batch", str(scenes), "track", "-o", str(tmp_path / "x"), "--scheduler",
               f"tcp://127.0.0.1:{_free_port()}"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 1 and "no Dask scheduler answers" in err and len(err.strip().splitlines()) == 1
    assert main(["batch", str(scenes), "track"]) == 2  # no -o
    assert "needs -o" in capsys.readouterr().err
    assert main(["batch", str(scenes), "track", "-o", str(tmp_path / "y"), "--workers", "0"]) == 2


def test_sources_are_handed_out_largest_first(tmp_path):
    # the longest-processing-time rule: a big video started last would leave the other
    # workers idle while it runs; ties and what is not on this machine keep source order
    from granvid.batch import by_size

    (tmp_path / "small.mp4").write_bytes(b"x" * 10)
    (tmp_path / "big.mp4").write_bytes(b"x" * 1000)
    seq = tmp_path / "seq"
    seq.mkdir()
    for k in range(3):
        (seq / f"{k:03d}.png").write_bytes(b"x" * 200)  # a frame folder: 600 bytes in all
    (tmp_path / "same.mp4").write_bytes(b"x" * 10)
    srcs = [str(tmp_path / n) for n in ("small.mp4", "big.mp4", "seq", "same.mp4")]
    srcs.append("rtsp://camera/stream")
    assert by_size(srcs) == [1, 2, 0, 3, 4]
