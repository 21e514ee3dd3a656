"""Video sources: files, frame folders, cameras, network streams, with optional depth.

:func:`open_source` is the one entry point. It returns a :class:`VideoSource`: an iterable of
:class:`~granvid.types.Frame` (RGB, converted from OpenCV's BGR exactly once, here) that is also a
context manager. ``start``/``stop``/``step`` select frames by their source index (``stop`` is
exclusive, as in Python slices); ``height`` resizes every frame keeping the aspect ratio (the
"processing height" habit of Frigate), and :attr:`VideoSource.scale` gives the factors to apply
to ground truth (see :func:`granvid.io.groundtruth.scale_boxes`).

Frame folders are recognised in these layouts (first match wins):
CDnet ``input/in%06d.jpg``, MOTChallenge ``img1/%06d.jpg``, OTB ``img/%04d.jpg``,
VOT ``imgs/%08d.jpg`` (also VOT's flat ``%08d.jpg``), and a plain folder of PNG/JPG/BMP/TIF files.
Files are sorted naturally (``2.png`` before ``10.png``). A single image file is a one-frame
source.
"""

from __future__ import annotations

import abc
import configparser
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from granvid.errors import GranvidError, ParameterError, SourceError
from granvid.types import Box, Frame

__all__ = [
    "VideoSource",
    "open_source",
    "to_source",
    "list_frame_files",
    "natural_key",
    "IMAGE_EXTENSIONS",
]


@dataclass(frozen=True)
class _Selection:
    """What to read of a source: rate override, frame range, processing height, channels."""

    fps: float | None = None
    start: int = 0
    stop: int | None = None
    step: int = 1
    height: int | None = None
    grayscale: bool = False


IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
_FOLDER_LAYOUTS = ("input", "img1", "img", "imgs")
_DEFAULT_FOLDER_FPS = 25.0


def to_source(box: Box, scale: tuple[float, float]) -> Box:
    """``box`` from frame (processing) coordinates back to the source's; ``scale`` is
    :attr:`VideoSource.scale`. Every box granvid writes to a file goes through it, so files
    hold the source video's pixels whatever ``height`` it was processed at."""
    sx, sy = scale
    return box.scale(1 / sx, 1 / sy)


def natural_key(name: str) -> list[object]:
    """Sort key that orders embedded numbers numerically (``f2`` < ``f10``)."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]


def read_image(path: str | os.PathLike[str], flag: int = cv2.IMREAD_COLOR) -> np.ndarray | None:
    """``cv2.imread`` that reads any path (the bytes are read by Python, so a name that is not
    UTF-8 works) and returns None for a file it cannot decode (a crafted header included)."""
    try:
        data = np.fromfile(os.fspath(path), np.uint8)
        return cv2.imdecode(data, flag) if data.size else None
    except (OSError, cv2.error, ValueError):
        return None


def _utf8_path(path: Path) -> None:
    """OpenCV and FFmpeg take paths as UTF-8 (a name that is not may crash them)."""
    try:
        os.fspath(path).encode("utf-8")
    except UnicodeEncodeError:
        raise SourceError(
            f"{os.fsencode(path)!r}: the file name is not valid UTF-8, which the video decoders "
            "cannot open; rename the file"
        ) from None


def list_frame_files(folder: str | os.PathLike[str]) -> tuple[Path, list[Path]]:
    """Find the frame images of a sequence folder.

    Returns the folder that holds the frames and the naturally sorted list of image files.
    Raises :class:`SourceError` when no image is found.
    """
    root = Path(folder)
    if root.is_file() and root.suffix.lower() in IMAGE_EXTENSIONS:  # one image: one frame
        return root.parent, [root]
    if not root.is_dir():
        raise SourceError(f"{root}: not a folder")
    candidates = [root / sub for sub in _FOLDER_LAYOUTS if (root / sub).is_dir()] + [root]
    for cand in candidates:
        files = [p for p in cand.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_EXTENSIONS]
        if files:
            files.sort(key=lambda p: natural_key(p.name))
            return cand, files
    raise SourceError(f"{root}: no image frames found (looked for {', '.join(IMAGE_EXTENSIONS)})")


class VideoSource(abc.ABC):
    """Iterable of :class:`Frame` with stream properties.

    Attributes
    ----------
    fps : float
        Frames per second of the source (of the selected frames when ``step > 1``, the source
        rate divided by ``step``).
    size : (int, int)
        ``(width, height)`` of the frames it yields (after resizing).
    native_size : (int, int)
        ``(width, height)`` of the source itself.
    frame_count : int or None
        Number of frames it will yield, ``None`` when unknown (cameras, streams, some files).
    description : str
        What it reads (path, camera index or URL) and, for files, the codec.
    live : bool
        A camera or a network stream (its frames cannot be read ahead and read again).
    """

    fps: float
    size: tuple[int, int]
    native_size: tuple[int, int]
    frame_count: int | None
    description: str
    codec: str | None = None
    live: bool = False

    def __init__(self) -> None:
        self._closed = False

    # -- to be provided by subclasses -----------------------------------------------------------
    @abc.abstractmethod
    def _raw_frames(self) -> Iterator[tuple[int, float, np.ndarray]]:
        """Yield ``(index, timestamp, rgb)`` of the selected frames at native size."""

    def _release(self) -> None:
        """Free the underlying handle."""

    # -- shared ----------------------------------------------------------------------------------
    @property
    def scale(self) -> tuple[float, float]:
        """``(sx, sy)``: multiply source coordinates by these to get frame coordinates."""
        return self.size[0] / self.native_size[0], self.size[1] / self.native_size[1]

    def _resize(self, img: np.ndarray) -> np.ndarray:
        if img.shape[1] == self.size[0] and img.shape[0] == self.size[1]:
            return img
        interp = cv2.INTER_AREA if img.shape[0] > self.size[1] else cv2.INTER_LINEAR
        return cv2.resize(img, self.size, interpolation=interp)

    def __iter__(self) -> Iterator[Frame]:
        if self._closed:
            raise SourceError(f"{self.description}: source is closed")
        depth_iter = self._depth._raw_frames() if self._depth is not None else None
        for index, ts, rgb in self._guarded_frames():
            depth = None
            if depth_iter is not None:
                try:
                    _, _, d = next(depth_iter)
                except StopIteration:
                    raise SourceError(
                        f"depth source {self._depth.description} ended before frame {index} of "
                        f"{self.description}"
                    ) from None
                depth = d if d.ndim == 2 else d[..., 0]
                if depth.shape[:2] != rgb.shape[:2]:
                    depth = cv2.resize(
                        depth, (rgb.shape[1], rgb.shape[0]), interpolation=cv2.INTER_NEAREST
                    )
                if self.size != self.native_size:
                    depth = cv2.resize(depth, self.size, interpolation=cv2.INTER_NEAREST)
            yield Frame(index=index, timestamp=ts, image=self._resize(rgb), depth=depth)

    def _guarded_frames(self) -> Iterator[tuple[int, float, np.ndarray]]:
        """:meth:`_raw_frames`, a decoder's own exception turned into one :class:`SourceError`
        naming the source."""
        raw = self._raw_frames()
        while True:
            try:
                item = next(raw)
            except StopIteration:
                return
            except GranvidError:
                raise
            except Exception as exc:
                raise SourceError(
                    f"{self.description}: reading failed ({type(exc).__name__}: {exc})"
                ) from None
            yield item

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._release()
            if self._depth is not None:
                self._depth.close()

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def last_index(self) -> int | None:
        """The source index of the last frame the selection gives (None when unknown)."""
        if not self.frame_count:
            return None
        return self._start + (self.frame_count - 1) * self._step

    def __len__(self) -> int:
        if self.frame_count is None:
            raise TypeError(f"{self.description}: frame count is unknown")
        return self.frame_count

    _depth: VideoSource | None = None

    def _setup(
        self,
        native_size: tuple[int, int],
        native_fps: float,
        native_count: int | None,
        sel: _Selection,
    ) -> None:
        start, stop, step, height = sel.start, sel.stop, sel.step, sel.height
        self.native_size = native_size
        self._start, self._step = start, step
        if native_count and start >= native_count:
            raise ParameterError(
                f"{self.description}: the frame range starts at {start} but the source has "
                f"{native_count} frames (0..{native_count - 1})"
            )
        self._stop = stop if native_count is None else min(stop or native_count, native_count)
        if self._stop is None:
            self.frame_count = None
        else:
            self.frame_count = max(0, -(-(self._stop - start) // step))
        self.fps = native_fps / step
        w, h = native_size
        if height is None:
            self.size = native_size
        else:
            self.size = (max(1, int(round(w * height / h))), int(height))

    def _selected(self, index: int) -> bool:
        return index >= self._start and (index - self._start) % self._step == 0

    def _done(self, index: int) -> bool:
        return self._stop is not None and index >= self._stop


# ------------------------------------------------------------------------------------------------
class FolderSource(VideoSource):
    """A folder of frame images (see the module docstring for the layouts)."""

    def __init__(self, path: Path, sel: _Selection) -> None:
        super().__init__()
        self._dir, self._files = list_frame_files(path)
        self._grayscale = sel.grayscale
        fps = sel.fps
        first = self._read(self._files[0])
        h, w = first.shape[:2]
        if fps is None:
            fps = _seqinfo_fps(Path(path)) or _DEFAULT_FOLDER_FPS
        self.description = str(self._dir if Path(path).is_dir() else path)
        self.codec = self._files[0].suffix.lower().lstrip(".")
        self._setup((w, h), fps, len(self._files), sel)

    def _read(self, p: Path) -> np.ndarray:
        flag = cv2.IMREAD_UNCHANGED if self._grayscale else cv2.IMREAD_COLOR
        img = read_image(p, flag)
        if img is None:
            raise SourceError(f"{p}: cannot read image (corrupt or unsupported format)")
        if self._grayscale:
            return img if img.ndim == 2 else img[..., 0]
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)

    def _raw_frames(self) -> Iterator[tuple[int, float, np.ndarray]]:
        w, h = self.native_size
        for i in range(self._start, self._stop, self._step):
            img = self._read(self._files[i])
            if img.shape[1] != w or img.shape[0] != h:
                raise SourceError(
                    f"{self._files[i]}: frame size {img.shape[1]}x{img.shape[0]} differs from "
                    f"the first frame's {w}x{h} (a folder must hold frames of one size)"
                )
            yield i, i / (self.fps * self._step), img


def _seqinfo_fps(root: Path) -> float | None:
    """``frameRate`` of a MOTChallenge ``seqinfo.ini`` in or above ``root``, if any."""
    for cand in (root / "seqinfo.ini", root.parent / "seqinfo.ini"):
        if cand.is_file():
            cp = configparser.ConfigParser()
            try:
                cp.read(cand)
                return float(cp["Sequence"]["frameRate"])
            except (KeyError, ValueError, configparser.Error):
                return None
    return None


# ------------------------------------------------------------------------------------------------
class CaptureSource(VideoSource):
    """A video file, camera or network stream read through ``cv2.VideoCapture``."""

    def __init__(
        self, target: str | int, description: str, *, is_file: bool, sel: _Selection
    ) -> None:
        super().__init__()
        self.live = not is_file
        self._cap = cv2.VideoCapture(target)
        self._grayscale = sel.grayscale
        fps = sel.fps
        self.description = description
        if not self._cap.isOpened():
            self._cap.release()
            raise SourceError(f"{description}: cannot be opened")
        w = int(self._cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(self._cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        native_fps = fps or float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if not np.isfinite(native_fps) or native_fps <= 0 or native_fps > 1000:
            native_fps = 30.0
        count: int | None = int(self._cap.get(cv2.CAP_PROP_FRAME_COUNT)) if is_file else None
        if count is not None and count <= 0:
            count = None
        fourcc = int(self._cap.get(cv2.CAP_PROP_FOURCC))
        self.codec = "".join(chr((fourcc >> 8 * k) & 0xFF) for k in range(4)).strip("\0 ") or None
        if w <= 0 or h <= 0:
            self._cap.release()
            raise SourceError(f"{description}: no video stream")
        self._is_file = is_file
        self._setup((w, h), native_fps, count, sel)
        self._native_fps = native_fps

    def _raw_frames(self) -> Iterator[tuple[int, float, np.ndarray]]:
        index = 0
        while not self._done(index):
            if not self._selected(index):
                if not self._cap.grab():
                    return
                index += 1
                continue
            ok, bgr = self._cap.read()
            if not ok or bgr is None:
                return
            if self._is_file:
                ts = float(self._cap.get(cv2.CAP_PROP_POS_MSEC)) / 1000.0
                if ts <= 0 and index > 0:
                    ts = index / self._native_fps
            else:
                ts = index / self._native_fps
            if self._grayscale:
                img = bgr if bgr.ndim == 2 else bgr[..., 0]
            else:
                img = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
            yield index, ts, img
            index += 1

    def _release(self) -> None:
        self._cap.release()


class PyAVSource(VideoSource):
    """A video file decoded with PyAV (FFmpeg); used when OpenCV cannot decode it.

    Timestamps come from the stream's presentation times, so variable-frame-rate files keep their
    real timing.
    """

    def __init__(self, path: Path, sel: _Selection) -> None:
        super().__init__()
        import av

        self._path = path
        self._grayscale = sel.grayscale
        fps = sel.fps
        try:
            self._container = av.open(str(path))
        except Exception as exc:  # FFmpeg's errors, and metadata that is not UTF-8
            raise SourceError(f"{path}: cannot decode video ({exc.__class__.__name__})") from None
        try:
            stream = self._container.streams.video[0]
            ctx = stream.codec_context
            w, h = (ctx.width, ctx.height) if ctx is not None else (0, 0)
            rate = fps or (float(stream.average_rate) if stream.average_rate else 30.0)
            count = stream.frames or None
        except Exception:  # no video stream, a codec FFmpeg does not know, a 0/0 rate
            w = h = 0
        if w <= 0 or h <= 0:
            self._container.close()
            raise SourceError(f"{path}: no decodable video stream")
        if not np.isfinite(rate) or not 0 < rate <= 1000:
            rate = 30.0
        self._stream = stream
        self.description = str(path)
        self.codec = stream.codec_context.name
        self._setup((w, h), rate, count, sel)

    def _raw_frames(self) -> Iterator[tuple[int, float, np.ndarray]]:
        import av

        index = 0
        try:
            for frame in self._container.decode(self._stream):
                if self._done(index):
                    return
                if self._selected(index):
                    ts = float(frame.time) if frame.time is not None else index / self.fps
                    fmt = "gray" if self._grayscale else "rgb24"
                    yield index, ts, frame.to_ndarray(format=fmt)
                index += 1
        except (av.error.FFmpegError, ValueError, UnicodeDecodeError) as exc:
            raise SourceError(f"{self._path}: decoding failed at frame {index}: {exc}") from None

    def _release(self) -> None:
        self._container.close()


# ------------------------------------------------------------------------------------------------
#: the largest processing height accepted (8K video's), so a typo cannot allocate terabytes
MAX_HEIGHT = 4320


def _check_selection(start: int, stop: int | None, step: int, height: int | None) -> None:
    if start < 0:
        raise ParameterError(f"start must be >= 0, got {start}")
    if stop is not None and stop < start:
        raise ParameterError(f"stop ({stop}) must be >= start ({start})")
    if step < 1:
        raise ParameterError(f"step must be >= 1, got {step}")
    if height is not None and not 1 <= height <= MAX_HEIGHT:
        raise ParameterError(f"height must be 1..{MAX_HEIGHT} pixels, got {height}")


def _opencv_decodes(path: Path) -> bool:
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            return False
        ok, frame = cap.read()
        return bool(ok) and frame is not None
    finally:
        cap.release()


def _open_one(spec: str | int | os.PathLike[str], sel: _Selection) -> VideoSource:
    if isinstance(spec, int) or (isinstance(spec, str) and spec.isdigit()):
        cam = int(spec)
        return CaptureSource(cam, f"camera {cam}", is_file=False, sel=sel)
    text = os.fspath(spec)
    if re.match(r"^(rtsp|rtsps|rtmp|http|https|udp|tcp)://", text, re.IGNORECASE):
        return CaptureSource(text, _redact(text), is_file=False, sel=sel)
    path = Path(text)
    if not path.exists():
        raise SourceError(f"{path}: no such file or folder")
    if path.is_dir():
        return FolderSource(path, sel)
    if path.stat().st_size == 0:
        raise SourceError(f"{path}: file is empty")
    if path.suffix.lower() in IMAGE_EXTENSIONS:
        return FolderSource(path, sel)  # a single image is a one-frame source
    _utf8_path(path)
    if _opencv_decodes(path):
        src: VideoSource = CaptureSource(str(path), str(path), is_file=True, sel=sel)
        if src.frame_count is not None and _looks_vfr(path):
            src.close()
            return PyAVSource(path, sel)
        return src
    return PyAVSource(path, sel)


def _guarded(open_one, spec, sel):  # noqa: ANN001, ANN202
    """A decoder library's own exception (a crafted header: ``cv2.error``, ``ZeroDivisionError``,
    ``AttributeError``) becomes a one-line :class:`SourceError`; granvid's errors pass."""
    try:
        return open_one(spec, sel)
    except GranvidError:
        raise
    except Exception as exc:
        raise SourceError(f"{spec}: cannot be read ({type(exc).__name__}: {exc})") from None


def _looks_vfr(path: Path) -> bool:
    """True when FFmpeg reports an average rate that differs from the nominal one (VFR)."""
    try:
        import av

        with av.open(str(path)) as c:
            s = c.streams.video[0]
            if s.average_rate and s.guessed_rate:
                return abs(float(s.average_rate) - float(s.guessed_rate)) > 0.01 * float(
                    s.guessed_rate
                )
    except Exception:  # noqa: BLE001 - probing only; OpenCV already decodes the file
        return False
    return False


def _redact(url: str) -> str:
    """URL without its password, for messages and logs."""
    return re.sub(r"//([^:/@]+):[^@/]*@", r"//\1:***@", url)


def open_source(
    spec: str | int | os.PathLike[str],
    *,
    depth: str | os.PathLike[str] | None = None,
    start: int = 0,
    stop: int | None = None,
    step: int = 1,
    height: int | None = None,
    fps: float | None = None,
) -> VideoSource:
    """Open a video file, a frame folder, a camera or a stream.

    Parameters
    ----------
    spec : str, int or path
        A video file (OpenCV; PyAV when OpenCV cannot decode it or it has a variable frame rate),
        a folder of frames (see the module docstring), a camera index (``0`` or ``"0"``) or an
        ``rtsp://`` / ``http(s)://`` URL.
    depth : str or path, optional
        Paired depth source (video or folder), read as one channel; it must have as many frames.
    start, stop, step : int
        Select source frames ``start, start + step, …`` below ``stop`` (exclusive).
    height : int, optional
        Resize frames to this height keeping the aspect ratio; :attr:`VideoSource.scale` gives
        the factors for ground truth.
    fps : float, optional
        Override the frame rate (folders default to ``seqinfo.ini``'s ``frameRate`` or 25).

    Raises
    ------
    SourceError
        Missing path, unreadable or corrupt video, empty folder, camera that does not open,
        depth source of a different length.
    ParameterError
        Impossible ``start``/``stop``/``step``/``height``/``fps``.

    Examples
    --------
    >>> import tempfile
    >>> from granvid.synth import make_scene
    >>> folder = make_scene("single", frames=3, seed=0).write(tempfile.mkdtemp())
    >>> with open_source(folder, height=120) as src:      # 320×240 frames, read at 160×120
    ...     for frame in src:
    ...         print(frame.index, frame.image.shape)
    0 (120, 160, 3)
    1 (120, 160, 3)
    2 (120, 160, 3)
    """
    _check_selection(start, stop, step, height)
    if fps is not None and not fps > 0:
        raise ParameterError(f"fps must be > 0, got {fps}")
    sel = _Selection(fps, start, stop, step, height)
    src = _guarded(_open_one, spec, sel)
    if depth is not None:
        try:
            dsrc = _guarded(_open_one, depth, _Selection(fps, start, stop, step, None, True))
        except Exception:
            src.close()
            raise
        if (
            src.frame_count is not None
            and dsrc.frame_count is not None
            and src.frame_count != dsrc.frame_count
        ):
            n_rgb, n_d = src.frame_count, dsrc.frame_count
            src.close()
            dsrc.close()
            raise SourceError(
                f"depth source {depth} has {n_d} frames but {spec} has {n_rgb} (they must pair)"
            )
        src._depth = dsrc
    return src
