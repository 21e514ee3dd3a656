"""NRFT's parameters: the book's (ch. 4, SPEC §4) and the documented decisions."""

from __future__ import annotations

from dataclasses import dataclass

from granvid.errors import ParameterError, check_choice

__all__ = ["NRFTConfig"]


@dataclass(frozen=True)
class NRFTConfig:
    """Every parameter of :class:`~granvid.track.nrft.NRFTTracker`; the steps named are those
    of the package docstring (:mod:`granvid.track.nrft`). Pixel values are at the processing
    size (``granvid track`` and ``analyze`` process at 240 px height). The defaults below are
    the book's reading (the preset ``book``); where NRFT is built by name (``granvid track``,
    ``make_tracker("nrft")``) its default is :meth:`granular` (package docstring).

    Attributes
    ----------
    thr : float, default 30
        ``Thr`` of the spatio-color granules (Eq. 3.1), gray levels (step 1).
    T1, T2 : float, default 15
        Granule change thresholds of ``δ_c`` (consecutive frames) and ``δ_P`` (against
        ``f_{t−p}`` and the background), Eq. 4.1–4.2; adapted per frame by Algorithm 2 within
        ``[T1/2, T1]`` and ``[T2, 2·T2]`` (step 3).
    P, P_max : int, default 4, 8
        Frames of history of the filter and the corner granules (Eq. 4.3–4.12); Algorithm 2
        raises ``P`` by 2 up to ``P_max`` when the filter's SNR is low.
    ThV, ThA : float, default 2, 1.5
        Velocity and acceleration granule widths, px (L∞), Eq. 4.8–4.11 (step 4).
    accel_min : int, default 2
        **[decision]** members an acceleration granule needs to add to the prediction; 1 is the
        literal Eq. 4.12.
    Th_O : float, default 0.5
        Location roughness ``RÕ`` above which the intuitionistic-entropy step runs (Eq. 4.13,
        steps 5–6).
    thr_c : float, default 5
        Colour-granule bin width per channel (Eq. 3.5) of ``RÕ``.
    colour_granules : {"grid", "eq3.5"}, default "grid"
        ``RÕ``'s colour granules: **[decision]** fixed bins of ``thr_c`` per channel (compiled),
        or Eq. 3.5's neighborhood granules over the model's and the predicted region's pixels
        (:func:`granvid.track.nrft.tracker.colour_roughness`): the same tracks on TUD-Campus
        and CDnet highway, a little better on OTB Crossing (walker found 0.117 against 0.058 of
        frames), 2–3× slower (``docs/deviations.md``).
    min_area : int, default 40
        Smallest object-map region taken as a detection, px.
    min_low : int, default 20
        Algorithm 2: fewer lower-approximation pixels than this lowers ``T1``.
    max_noise : float, default 0.9
        Algorithm 2: a boundary share above this raises ``T2``.
    snr_min : float, default −6
        Algorithm 2: a filter SNR (Eq. 4.7, dB) below this raises ``P``.
    max_missing : int, default 20
        Frames a confirmed track coasts without support before it ends (step 7).
    match_iou : float, default 0.1
        IoU between a track's prediction and a region for the region to support it.
    partial : float, default 0.95
        A region below ``partial`` × the model's median area (or above its inverse) raises an
        occlusion (merge) suspicion (step 5).
    object_maps : int, default 1
        **[decision]** how many of the ``P`` filter maps form the object map (1: the change
        ``t−1 → t`` confirmed by ``δ_P``).
    background : bool, default True
        **[decision]** ``δ_P`` also holds the granules off the long-horizon three-point
        background (step 1); False gives the literal inputs.
    join : int, default 7
        **[decision]** object-map regions closer than this many px are one object.
    past : {"background", "frames"}, default "background"
        ``δ_P`` against the background only, or also against each of the last ``P`` frames
        (the literal Eq. 4.2).
    overlap : bool, default False
        Overlapping spatio-color granules (**[decision]** non-overlapping for speed).
    complement : {"recompute", "one-minus"}, default "recompute"
        ``EI_B`` recomputed for the granule put in the background, or ``1 − EI_O`` (step 6).
    cardinality : {"pixels", "overlapping"}, default "pixels"
        What ``‖·‖`` counts in step 6's ``RO`` (Eq. 4.14/4.17): **[decision]** pixels, or the
        overlapping cardinality of the model's granules (:mod:`granvid.rough.cardinality`;
        :func:`granvid.track.nrft.entropy.granule_entropies`). The same tracks on TUD-Campus,
        CDnet highway and OTB Crossing either way (``docs/deviations.md``).
    object_map : {"upper", "lower", "granular"}, default "upper"
        Objects split from the upper or the lower NRS filter maps (step 2), or **[switch]**
        from the granular segmenter's decision on this frame's granules (:meth:`granular`).
    upper_share : float, default 0.7
        **[decision]** variable precision of the upper maps: a granule of ``U_c`` outside
        ``I_c`` stays when at least this share of its pixels is off the background; 0 is the
        literal Eq. 4.6.
    corners : int, default 4
        **[decision]** of the four box corners, how many must show consistent shifts to confirm
        a track (2 suits pedestrians: a walker's feet corners jitter by the stride).
    border : {"free", "all"}, default "free"
        **[decision]** corners held by the frame's edge are left out of the counts, or all count.
    noise_window : float, default 1
        **[decision]** a noise shift (``|ℵ_V| = 1`` on every corner) in the last
        ``noise_window · P`` frames blocks confirmation.
    beta : float, default 0.5
        ``object_map="granular"``: the inclusion degree a granule needs.
    pace : float, default 0.5
        **[decision]** confirmation needs a net corner move of at least ``pace · ThV`` px per
        frame (a jittering distractor's shifts cancel out).
    straight : float, default 0 (off; 0.5 in :meth:`granular`)
        **[switch]** confirmation needs the box centre's net move over its last ``2P`` frames
        to be at least this share of the path's length (scale-free: a jittering distractor's
        path goes nowhere, a far car's at 1 px/frame does); 0 turns the test off.
    ThV_rel : float, default 0 (off; 0.045 in :meth:`granular`)
        **[switch]** confirmation's velocity granules are ``max(ThV, ThV_rel · h)`` wide for
        a box ``h`` px tall (a box's jitter grows with the object: 4 px for a 90 px walker);
        0 is ``ThV`` alone.
    stack_gap, stack_overlap : float, default 0 (off; 0.3 in :meth:`granular`), 0.8
        **[switch]** regions one above the other, the narrower's columns at least
        ``stack_overlap`` inside the other's and at most ``stack_gap`` × the taller's height
        apart, are one object: an upright body whose jacket and trousers are found apart
        (:func:`~granvid.track.nrft.tracker.stacked_groups`); ``stack_gap`` 0 turns it off.
    fill_gap, fill_share : float, default 0 (off; 1 in :meth:`granular`), 0.5
        **[switch]** stacked regions (as ``stack_gap``) at most ``fill_gap`` × the taller
        one's height apart are one object when at least ``fill_share`` of the pixels between
        them (their shared columns) are off the three-point background (``background``): the
        head and trousers of a walker whose jacket's granule is mostly the wall behind him —
        its granule does not change, its pixels do. Two cars one behind the other in a lane
        have road between them, which is background. ``fill_gap`` 0 turns it off.
    grown_iou : float, default 2 (off; 0.6 in :meth:`granular`)
        **[switch]** a region larger than the model (step 5's merge suspicion) whose box
        still overlaps the prediction at this IoU is the object grown (an approaching car),
        not a merge; above 1 turns it off.
    alike : {"own", "fixed"}, default "own" ("fixed" in :meth:`granular`)
        **[decision]** when a track without a region has stopped (step 7, the tracker's
        ``_unseen``): its last place must look like its model, ``RÕ`` at most
        ``Th_O / 2`` there (``"fixed"``) — or, ``"own"``, at most the largest ``RÕ`` the track
        had where it was seen in its last ``P`` frames when that is larger (up to ``Th_O``): on
        compressed video the colour test of an object seen in full reads 0.15–0.4, not 0–0.1,
        and a stopped walker coasted on (H.264 ``stop-go`` seed 2). The same tracks on every
        rendered scene and real dev sequence; in :meth:`granular` ``"own"`` cost TUD-Campus
        0.05 MOTA, so it keeps ``"fixed"`` (``docs/results/ch4.md``).
    stop_off : float, default 0 (off; 0.3 in :meth:`granular`)
        **[switch]** a track without a region stops only when at least this share of its
        last region's pixels is still off the three-point background (``background``): an
        object that stands is still there, a place it left is background again, whatever
        the colour test says (:meth:`~granvid.track.nrft.tracker.NRFTTracker._still_there`).
        0 is the colour test alone.
    drift : bool, default True
        **[decision]** step 5's colour test is made again at the region's own box when it fails
        at the prediction: a region of the model's size (neither ``partial`` nor grown) whose
        colours match the model (``RÕ ≤ Th_O`` there) is the object, and the prediction had
        drifted off it — nothing hides it. Without it a coasting box that slid off its object
        kept failing the test at every frame (``RÕ`` high because the box is off) and coasted on
        beside the object it should have taken (an H.264 copy of the demo scene: a walker
        coasted 50 frames backwards beside himself). False is the literal step 5.
    prime : bool, default False (True in :meth:`granular`)
        **[switch]** :meth:`~granvid.track.nrft.tracker.NRFTTracker.prime` (the first frames
        of a file, ``granvid track --prime``) starts the three-point background at their
        median instead of the first frame's values (:mod:`granvid.segment.granular`, step 4).
        Measured with 60 frames (``docs/results/ch4.md``): with :meth:`granular` TUD-Campus
        MOTA / IDF1 0.003 / 0.148 → 0.089 / 0.285, CDnet highway 0.433 / 0.594 → 0.475 /
        0.620 (with ``straight_on="centre"``), the synthetic scenes 0.838 / 0.771 → 0.849 /
        0.805 (rendered / H.264); with the book's reading, whose background update absorbs
        whatever stands still (the first frame's objects included), the highway 0.271 / 0.468
        → 0.238 / 0.451: off there.

    straight_on : {"centre", "free"}, default "centre" ("free" in :meth:`granular`)
        **[decision]** the path ``straight`` measures: the box centre's, or (``"free"``, with
        ``border="free"``) the mean of the corners the frame's edge did not hold (the
        corners that carry the object's motion, as step 4 counts them). A far car coming in
        at the top edge has its box's top held at y = 0 while its bottom moves down: its
        centre moves at half its speed and its sideways jitter made the path "go nowhere", so
        it was never confirmed and a new tentative track was spawned every ``2P`` frames
        (CDnet highway: one car 69 frames). With ``"free"`` the highway 0.475 / 0.620 →
        0.510 / 0.631 MOTA / IDF1, every other dev sequence and synthetic scene the same
        (``docs/results/ch4.md``).

    new_look : bool, default False (True in :meth:`granular`)
        **[switch]** step 5's colour test that keeps failing (``RÕ > Th_O`` at the
        prediction and at the region's box) on a region of the model's size at the
        prediction counts towards the ``P`` frames after which a region is the object's new
        state, as a size change does: the object changed its look (a far car's colours shift
        as it approaches, under compression), nothing hides it. Without it such a track
        coasted frame after frame beside the region that was its object, its model never
        relearnt (CDnet highway: a car 27 frames, then again). Measured
        (``docs/results/ch4.md``, eighth round): CDnet highway 0.510 / 0.631 → 0.538 / 0.650
        MOTA / IDF1, OTB Crossing found 0.133 → 0.233, TUD-Campus and the synthetic scenes
        (rendered and H.264) the same.
    trend : float, default 0 (off; 6 in :meth:`granular`)
        **[switch]** a tentative track whose path fails ``straight`` is still confirmed when
        the path drifts surely: the least-squares line's slope over its standard error
        (:func:`~granvid.track.nrft.motion.trend_strength`, over the same ``2P + 1`` points)
        is at least ``trend``. ``straight`` compares the net move with the path's length,
        about ``v / σ`` for a speed ``v`` and a jitter ``σ`` however long the path: a far car
        moving 0.3 px/frame whose box wobbles by a pixel never passes it, while the slope's
        t-statistic grows with the path's length for a mover and stays about 1 for a jitter
        about one place. 0 turns it off. With ``new_look``, measured: the highway 0.538 /
        0.650 → 0.569 / 0.674 (4: 0.574 / 0.678, 8: 0.569 / 0.673), Crossing 0.233 →
        0.208, TUD-Campus and the synthetic scenes the same.
    coast_fit : int, default 0 (off; 16 in :meth:`granular`)
        **[switch]** a hidden (``occluded``) track coasts along the least-squares line of its
        last ``coast_fit`` observed box centres
        (:func:`~granvid.track.nrft.motion.coast_velocity`), when that line's slope agrees,
        within two standard errors on each axis, with the slope over its last
        ``max(P + 1, 4)`` centres; otherwise (the object turned, stopped or started within
        the window) along Eq. 4.12's velocity granules, as with 0. Eq. 4.12 takes the
        velocity from the last ``P`` corner shifts, whose noise (a box's jitter of a pixel or
        two, more after compression) the coast carries on for every hidden frame: a walker
        behind a pole drifted 10 px down in 10 frames (``occlusion`` seed 3 after H.264), so
        that he was not found again where he came out. Measured (``docs/results/ch4.md``,
        ninth round): CDnet highway 0.616 / 0.701 → 0.636 / 0.715 MOTA / IDF1, TUD-Campus
        0.097 / 0.283 → 0.095 / 0.328 (HOTA 0.223 → 0.245), OTB Crossing found 0.242 → 0.283,
        synthetic 0.883 / 0.843 → 0.896 / 0.869 (rendered / H.264; no scene and seed lower);
        32: the same but Crossing 0.258.
    lineage : bool, default False (True in :meth:`granular`)
        **[switch]** a tentative track spawned where another tentative track ended within the
        last 3 frames (boxes at IoU ≥ 0.3) is the same object seen again: it takes that
        one's first frame and first box — the ``first_frame`` / ``first_box`` it reports,
        which date an object's ``new`` event (:mod:`granvid.concept.conceptualizer`) — and,
        when that one ended by missing its region twice (a flicker, not its ``2P`` hits), its
        path and hits, so the path test sees the whole path and the lineage's life is still
        bounded by ``2P`` hits (:meth:`~granvid.track.nrft.tracker.NRFTTracker._inherit`).
        Measured (``docs/results/ch4.md``, eighth round): CDnet highway 0.569 / 0.674 →
        0.581 / 0.682 MOTA / IDF1, its ``new`` events as JPG and as MP4 agree on 14 of 22
        (13) and are dated nearer the ground truth's first frames (a car first seen at 617
        dated 613, was 616; one at 701 dated 704, was 714); TUD-Campus, Crossing, 480 px and
        the synthetic scenes (seeds 0–7) the same.
    edge_hold : bool, default False
        **[switch]** with ``border="free"``, the prediction of a box one of whose sides lies
        on the frame's edge while its free corners move away from it (an object coming in):
        that side stays on the edge and the others move (Eq. 4.12 per corner), and while the
        track coasts its box stays along that axis; False translates the whole box
        (:meth:`~granvid.track.nrft.tracker.NRFTTracker._predict`). Measured with the
        :meth:`granular` preset: the highway 0.569 / 0.674 → 0.599 / 0.691, TUD-Campus
        0.089 / 0.285 → 0.067 / 0.257, at 480 px the highway 0.402 → 0.393 and TUD-Campus
        0.150 → 0.178, Crossing 0.208 → 0.192, the synthetic scenes the same: a wash, off.

    :meth:`granular` is the granular object evidence for real video, measured on every dev
    sequence; :meth:`crowd` the setting measured on TUD-Campus (``docs/results/ch4.md``). String
    fields are checked: a typo is a :class:`~granvid.errors.ParameterError`, never a silent
    change of method.
    """

    thr: float = 30.0
    T1: float = 15.0
    T2: float = 15.0
    P: int = 4
    P_max: int = 8
    ThV: float = 2.0
    ThA: float = 1.5
    accel_min: int = 2
    Th_O: float = 0.5
    thr_c: float = 5.0
    min_area: int = 40
    min_low: int = 20
    max_noise: float = 0.9
    snr_min: float = -6.0
    max_missing: int = 20
    match_iou: float = 0.1
    partial: float = 0.95
    object_maps: int = 1
    background: bool = True
    join: int = 7
    past: str = "background"
    overlap: bool = False
    complement: str = "recompute"
    cardinality: str = "pixels"
    colour_granules: str = "grid"
    object_map: str = "upper"
    upper_share: float = 0.7
    corners: int = 4
    border: str = "free"
    noise_window: float = 1.0
    beta: float = 0.5
    pace: float = 0.5
    straight: float = 0.0
    ThV_rel: float = 0.0
    stack_gap: float = 0.0
    stack_overlap: float = 0.8
    fill_gap: float = 0.0
    fill_share: float = 0.5
    grown_iou: float = 2.0
    drift: bool = True
    alike: str = "own"
    stop_off: float = 0.0
    prime: bool = False
    straight_on: str = "centre"
    edge_hold: bool = False
    new_look: bool = False
    trend: float = 0.0
    lineage: bool = False
    coast_fit: int = 0

    @classmethod
    def granular(cls, **overrides) -> NRFTConfig:
        """Real static-camera video: objects from the granular segmenter's decision
        (``object_map="granular"``, touching regions only, ≥ 100 px), the stacked pieces of an
        upright body joined (``stack_gap`` 0.3, and up to a piece's height apart when what lies
        between them is off the background, ``fill_gap`` 1), a grown region that still
        overlaps its prediction taken as the object (``grown_iou`` 0.6), a confirmation
        that asks for a path that goes somewhere (``straight`` 0.5) instead of four steady
        corners (two corners, ``ThV_rel`` 0.045, ``pace`` 0.1, no noise window), and a stop
        only where the object is still off the background (``stop_off`` 0.3: synthetic 0.838
        rendered / 0.771 after H.264 against 0.827 / 0.726 without it, no scene lower; the
        highway 0.433 against 0.441 MOTA, TUD-Campus and Crossing the same), a background
        that starts from the median of a file's first frames (``prime``) and a path measured
        on the corners the frame's edge does not hold (``straight_on``), a colour change
        that lasts ``P`` frames taken as the object's new look (``new_look``) and a slow
        path confirmed by its trend (``trend`` 6); an object's first frame is its lineage's
        (``lineage``); a hidden object coasts along its observed line (``coast_fit`` 16).
        Measured on
        TUD-Campus, CDnet highway, OTB Crossing and the synthetic scenes (seeds 0–3): better
        than the defaults on all three real sequences; on the synthetic scenes 0.827 against
        the defaults' 0.832, two scenes (``multi``, ``sudden-change``) 0.03–0.04 behind, and
        1.2–1.4× the defaults' time; after H.264 0.726 against 0.704 (``docs/results/ch4.md``).
        **[decision]** the default preset of NRFT built by name (package docstring)."""
        base = {
            "object_map": "granular",
            "join": 1,
            "min_area": 100,
            "stack_gap": 0.3,
            "fill_gap": 1.0,
            "alike": "fixed",
            "grown_iou": 0.6,
            "straight": 0.5,
            "ThV_rel": 0.045,
            "pace": 0.1,
            "corners": 2,
            "noise_window": 0.0,
            "stop_off": 0.3,
            "prime": True,
            "straight_on": "free",
            "new_look": True,
            "trend": 6.0,
            "lineage": True,
            "coast_fit": 16,
        }
        return cls(**{**base, **overrides})

    @classmethod
    def crowd(cls, **overrides) -> NRFTConfig:
        """Pedestrians on real video: finer granules (Thr 15),
        objects from the lower maps, ``ThV`` 4 px, two consistent corners, every corner
        counted (``border="all"``) and no noise window (a walker's box jitters like a noise
        mover's). Chosen on TUD-Campus itself, it fails synthetic scenes and OTB Crossing's
        walker (the numbers: ``docs/results/ch4.md``)."""
        base = {
            "thr": 15.0,
            "object_map": "lower",
            "ThV": 4.0,
            "corners": 2,
            "border": "all",
            "noise_window": 0.0,
        }
        return cls(**{**base, **overrides})

    def __post_init__(self) -> None:
        if self.P < 1 or self.P_max < self.P:
            raise ParameterError(f"need 1 <= P <= P_max, got P={self.P}, P_max={self.P_max}")
        if self.thr <= 0 or self.T1 <= 0 or self.T2 <= 0:
            raise ParameterError("thr, T1 and T2 must be > 0")
        check_choice("object_map", self.object_map, ("upper", "lower", "granular"))
        check_choice("past", self.past, ("background", "frames"))
        check_choice("straight_on", self.straight_on, ("centre", "free"))
        check_choice("border", self.border, ("free", "all"))
        check_choice("complement", self.complement, ("recompute", "one-minus"))
        check_choice("cardinality", self.cardinality, ("pixels", "overlapping"))
        check_choice("colour_granules", self.colour_granules, ("grid", "eq3.5"))
        check_choice("alike", self.alike, ("own", "fixed"))
        if not 0.0 <= self.upper_share <= 1.0:
            raise ParameterError(f"upper_share must be in [0, 1], got {self.upper_share}")
        if self.accel_min < 1:
            raise ParameterError(f"accel_min must be >= 1, got {self.accel_min}")
        if not 1 <= self.corners <= 4:
            raise ParameterError(f"corners must be 1..4, got {self.corners}")
        if not 0 < self.beta <= 1 or not self.pace >= 0:
            raise ParameterError(f"need 0 < beta <= 1 and pace >= 0, got {self.beta}, {self.pace}")
        if not 0 <= self.straight < 1 or not self.ThV_rel >= 0 or not self.grown_iou > 0:
            raise ParameterError(
                "need 0 <= straight < 1, ThV_rel >= 0 and grown_iou > 0, got "
                f"{self.straight}, {self.ThV_rel}, {self.grown_iou}"
            )
        if not self.stack_gap >= 0 or not 0 < self.stack_overlap <= 1:
            raise ParameterError(
                f"need stack_gap >= 0 and 0 < stack_overlap <= 1, got {self.stack_gap}, "
                f"{self.stack_overlap}"
            )
        if not self.fill_gap >= 0 or not 0 < self.fill_share <= 1:
            raise ParameterError(
                f"need fill_gap >= 0 and 0 < fill_share <= 1, got {self.fill_gap}, "
                f"{self.fill_share}"
            )
        if not 0 <= self.stop_off <= 1:
            raise ParameterError(f"stop_off must be in [0, 1], got {self.stop_off}")
        if self.coast_fit < 0:
            raise ParameterError(f"coast_fit must be >= 0, got {self.coast_fit}")
        if not self.trend >= 0:
            raise ParameterError(f"trend must be >= 0, got {self.trend}")
        if not self.noise_window >= 0:
            raise ParameterError(f"noise_window must be >= 0, got {self.noise_window}")
        if self.object_maps < 1 or self.join < 0 or self.min_area < 1 or self.max_missing < 0:
            raise ParameterError(
                "need object_maps >= 1, join >= 0, min_area >= 1 and max_missing >= 0"
            )
        if not 0 < self.partial <= 1 or not 0 <= self.match_iou <= 1 or self.thr_c < 1:
            raise ParameterError("need 0 < partial <= 1, 0 <= match_iou <= 1 and thr_c >= 1")
