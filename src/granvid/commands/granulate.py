"""``granvid granulate SOURCE --method M -o OUT``: see the granules of a frame (book Fig. 3.2)."""

from __future__ import annotations

import argparse

from granvid.cli import command

METHODS = ("windows", "quadtree", "spatio-color", "spatio-temporal")


@command("granulate", "draw the granules of an image or video frames")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands._common import add_output_args

    p.add_argument("source", help="image file, video file, frame folder")
    p.add_argument("--method", choices=METHODS, default="spatio-color", help="the granulation")
    p.add_argument(
        "--thr",
        default="30",
        help="threshold(s), comma separated (spatio-color Thr, quadtree GrTh, "
        "spatio-temporal Thr_t, windows side); one panel each. "
        "'auto' = the method's own rule (quadtree, spatio-temporal)",
    )
    p.add_argument("--overlap", action="store_true", help="overlapping spatio-color granules")
    p.add_argument(
        "--connectivity",
        type=int,
        choices=(4, 8),
        default=4,
        help="pixel connectivity of spatio-color and spatio-temporal granules",
    )
    p.add_argument("--P", type=int, default=6, help="previous frames for spatio-temporal")
    p.add_argument("--frames", metavar="A:B", default="0:1",
                   help="frame range to draw (0-based, B exclusive)")  # fmt: skip
    p.add_argument("--height", type=int, help="processing height in pixels")
    add_output_args(p)
    p.add_argument(
        "--save-video",
        action="store_true",
        help="also write granules.mp4 (first threshold) over the selected frames",
    )


def _thresholds(text: str) -> list[float | None]:
    from granvid.errors import ParameterError

    out: list[float | None] = []
    for t in text.split(","):
        t = t.strip()
        if t == "auto":
            out.append(None)
            continue
        try:
            v = float(t)
        except ValueError:
            raise ParameterError(f"--thr takes numbers or 'auto', got {t!r}") from None
        if v <= 0:
            raise ParameterError(f"--thr values must be > 0, got {v}")
        out.append(v)
    return out


def _makers(args: argparse.Namespace, thrs: list[float | None]) -> list:
    """One granulator per threshold."""
    from granvid.granules import Quadtree, SpatioColor, SpatioTemporal, windows
    from granvid.types import to_gray

    makers = []
    for t in thrs:
        if args.method == "windows":
            makers.append(lambda im, t=int(t): windows(im.shape[:2], t, image=im))
        elif args.method == "quadtree":
            q = Quadtree(threshold=t)
            makers.append(lambda im, q=q: q(to_gray(im)))
        elif args.method == "spatio-color":
            makers.append(SpatioColor(t, connectivity=args.connectivity, overlap=args.overlap))
        else:
            makers.append(SpatioTemporal(args.P, thr_t=t, connectivity=args.connectivity))
    return makers


class _Panels:
    """The stage: every threshold's granules of the frame, drawn (``None`` for a frame before
    the range, which spatio-temporal granules only remember). Result: the panel strip, the
    first panel, and a ``granules.csv`` row per threshold."""

    def __init__(self, args: argparse.Namespace, thrs: list[float | None], start: int) -> None:
        self.method, self.thrs, self.start = args.method, thrs, start
        self.makers = _makers(args, thrs)

    def __call__(self, f):  # noqa: ANN001, ANN204
        import time

        from granvid.granules.draw import draw_granules, panel

        pics, titles, rows = [], [], []
        for t, make in zip(self.thrs, self.makers):
            t1 = time.perf_counter()
            if self.method == "spatio-temporal":
                g = make.update(f.image)
                if g is None:
                    continue
                shown = g.params["thr_t"]
                pic = draw_granules(f.image, g, moving=g.mean[:, 0] >= shown)
            else:
                g = make(f.image)
                pic = draw_granules(f.image, g)
                shown = g.params.get("threshold", t)  # quadtree's GrTh may come from its rule
            ms = 1000 * (time.perf_counter() - t1)
            rows.append({"frame": f.index, "thr": shown, "granules": g.n, "ms": ms})
            pics.append(pic)
            titles.append(f"{self.method} {shown:.4g}: {g.n} granules")
        if not pics or f.index < self.start:
            return None
        return panel([f.image] + pics, ["input"] + titles), pics[0], rows


class _Pictures:
    """``granules_%06d.png``, the panel strip of each drawn frame."""

    def __init__(self, out) -> None:  # noqa: ANN001
        self.out, self.first, self.n = out, None, 0

    def write(self, step) -> None:  # noqa: ANN001
        import cv2

        if step.result is None:
            return
        p = self.out / f"granules_{step.frame.index:06d}.png"
        cv2.imwrite(str(p), cv2.cvtColor(step.result[0], cv2.COLOR_RGB2BGR))
        self.first, self.n = self.first or p, self.n + 1

    def close(self) -> dict:
        return {"files": {"first_picture": str(self.first)}} if self.first else {}


def run(args: argparse.Namespace) -> int:
    from granvid import outputs as o
    from granvid.commands._common import output_folder, parse_frames
    from granvid.errors import ParameterError, SourceError
    from granvid.io import open_source
    from granvid.run import run as run_loop

    thrs = _thresholds(args.thr)
    if args.method in ("windows", "spatio-color") and None in thrs:
        raise ParameterError(f"--thr auto is not defined for {args.method}")
    start, stop = parse_frames(args.frames)
    need = args.P if args.method == "spatio-temporal" else 0  # the frames before it remembers
    src = open_source(args.source, start=max(0, start - need), stop=stop, height=args.height)
    if args.method == "spatio-temporal" and src.frame_count == 1:
        src.close()
        raise ParameterError("spatio-temporal granules need a video, not one image")
    out = output_folder(args)
    pictures = _Pictures(out)
    outs = [
        o.Table(
            out / "granules.csv",
            ["frame", "thr", "granules", "ms"],
            lambda s: s.result[2] if s.result else None,
            key="table",
        ),
        pictures,
    ]
    if args.save_video:
        outs.append(
            o.AnnotatedVideo(
                out / "granules.mp4", 10.0, lambda s: s.result[1] if s.result else None
            )
        )
    run_loop(src, _Panels(args, thrs, start), outs, command="granulate", out=out,
             name=args.source)  # fmt: skip
    if not pictures.n:
        raise SourceError(f"{args.source}: no frame to draw in the range {args.frames}")
    print(f"wrote {pictures.n} picture(s) to {out}")
    return 0
