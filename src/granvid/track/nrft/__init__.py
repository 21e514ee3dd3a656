"""NRFT: neighborhood rough filter tracking (book ch. 4, SPEC §4) — unsupervised, through overlap
and total occlusion.

**Status: experimental** (``granvid track --method nrft``). Every measured number — the
synthetic scenes, TUD-Campus, CDnet highway, OTB Crossing, the speed against MOG2, and the
evidence behind each **[decision]** below — is in ``docs/results/ch4.md``.

Two readings: :class:`NRFTConfig` as it stands (``NRFTConfig()``, the preset ``book``) is the
book's method with the decisions below; :meth:`NRFTConfig.granular` (the preset ``granular``)
takes the objects from the granular segmenter and joins an upright body's pieces. **[decision]**
(2026-12-18) wherever NRFT is built by name — ``granvid track``, ``analyze``, ``watch``,
``batch``, ``make_tracker("nrft")``, the conceptualizer's tracks — its default preset is
``granular``: it is ahead of ``book`` on TUD-Campus, CDnet highway, OTB Crossing and the
synthetic scenes after H.264, within 0.005 on the rendered synthetic scenes' mean, and it
confirms walkers on TUD-Campus where ``book`` confirms none (``docs/results/ch4.md``).
``NRFTTracker()`` with no config is the book's reading.

The package: :mod:`~granvid.track.nrft.config` (every parameter), :mod:`~.filter` (steps 1–3),
:mod:`~.motion` (step 4's granules), :mod:`~.entropy` (step 6), :mod:`~.tracker` (the
per-frame algorithm and identities).

Per frame (Algorithm 3):

1. **Granules and temporal inputs.** Spatio-color granules of the current frame (Eq. 3.1,
   Thr = 30, non-overlapping **[decision]** for speed; ``overlap=True`` is a switch). A granule's
   value in a frame is its mean colour over its pixels there (static camera). ``δ_c`` = granules
   whose value changes by more than ``T1`` between consecutive frames ``t−c → t−c+1``;
   ``δ_p`` = granules whose value in ``f_t`` differs by more than ``T2`` from ``f_{t−p}``;
   ``δ_P = ∪_p δ_p`` (Eq. 4.1–4.2; L∞ over channels). **[decision]** ``δ_P`` also holds the
   granules whose value differs by more than ``T2`` from the long-horizon three-point
   background (:class:`~granvid.segment.granular.ThreePointModel`, ch. 2's TPE over the whole
   stream, updated outside the object map): the granules of a uniformly coloured body change
   little between frames, so without it only an object's edges would pass the filter
   (``background=False`` gives the literal inputs).
2. **NRS filter** (Eq. 4.3–4.6), for ``c = 1..P``: ``U_c = δ_P ∪ δ_c``, ``I_c = δ_P ∩ δ_c``;
   ``low(O_c)`` = the granules of ``I_c``; ``upp(O_c)`` = the granules of ``U_c`` that meet
   ``I_c`` (the book prints "= ∅"; "≠ ∅" is meant), taken as the connected regions of ``U_c``
   that contain ``I_c`` pixels. All ``P`` maps are kept (:attr:`NRFTTracker.filter_maps`);
   **[decision]** the current frame's object map is the union of the first ``object_maps``
   (default 1: the change ``t−1 → t`` confirmed by ``δ_P``) — the union of all ``P`` maps
   would also hold where the object was during the last ``P`` frames. Objects are split from
   the upper maps (``object_map="upper"``, default: a uniformly coloured body changes only at
   its edges, which are ``I_c``) or from the lower ones (``"lower"``: on crowded real video the
   upper maps join everyone through large changed granules), or **[switch]** (``"granular"``)
   from the granular segmenter's decision on this frame's granules — the variable-precision
   (``κ ≥ beta``) lower approximation of the pixels off the long-horizon three-point
   background (:mod:`granvid.segment.granular`, the project's best foreground on CDnet),
   opened and closed as the foreground baselines do, the background then updated outside it
   (the default preset's, ``granular``; ``docs/results/ch4.md`` has it on every dev sequence).
   **[decision]** (variable
   precision, ``upper_share``, default 0.7) a granule of ``U_c`` outside ``I_c`` stays in
   ``U_c`` only when at least that share of its pixels are off the background (the
   three-point band test, Eq. 2.8): a large ground or façade granule that a walker's legs
   crossed changes its mean and so enters ``δ_c`` and ``δ_P`` with a few changed pixels, and
   chained every walker and trail into one region; an object's own granules are off the
   background almost entirely. ``0`` is the literal Eq. 4.6.
3. **Filter SNR** (Eq. 4.7) ``20·log10(|low| / (|upp| − |low|))`` and Algorithm 2: too few lower
   pixels → ``T1 *= 0.8``; boundary share above ``max_noise`` → ``T2 *= 1.25``; otherwise an SNR
   below ``snr_min`` → ``P += 2`` (up to ``P_max``). Logged per frame (:attr:`NRFTTracker.log`).
4. **Objects and velocity/acceleration granules** (Eq. 4.8–4.12). The object map's connected
   regions are the detections. Each track keeps its four box corners over the last ``P`` frames;
   ``V = corner_c − corner_{c−1}``, ``A = V_c − V_{c−1}``; the velocity granule ``ℵ_V`` holds the
   shifts within ``ThV`` of the latest one (``ℵ_A`` likewise with ``ThA``); each corner is
   predicted to move by ``mean(ℵ_V) + mean(ℵ_A)``; **[decision]** an acceleration granule
   of fewer than ``accel_min`` (default 2) members adds nothing: ``|ℵ_A| = 1`` — the latest
   change of velocity agrees with no earlier one — is noise by the book's own rule for ``ℵ_V``
   (a one-off jump of a corner would otherwise bend the prediction for the next frames;
   ``1`` is the literal Eq. 4.12). A new region becomes a track once it has been
   followed for ``P`` frames with ``|ℵ_V| > P/2`` (consistent mover) on ``corners`` of its four
   corners (**[decision]** default 4, every corner; a walking person's feet corners jitter by
   their stride, so 2 suits pedestrians). **[decision]** (``border="free"``, default) a
   corner that lay on the frame's edge in that history is left out (of both counts below)
   while at least one corner is free: an object entering the frame has the corners on the
   entry side held by the edge, then moving once it is in, so on four corners it could not
   show consistent shifts until ``P`` frames after it had fully entered; ``"all"`` counts
   every corner. ``|ℵ_V| = 1`` marks a random (noise) mover:
   **[decision]** a region that showed such a noise shift — ``|ℵ_V| = 1`` on all four corners
   — within its last ``noise_window · P`` frames is not confirmed (a jittering distractor's
   shifts agree by chance now and then, a mover's whole box never stops agreeing), and one
   followed for ``2P`` frames without confirmation is dropped.
5. **Roughness of the location estimate** (Eq. 4.13)
   ``RÕ = 1 − |colorgran(L̃) ∩ colorgran(O_m)| / |colorgran(O_m)|`` over the colour granules
   (Eq. 3.5) of the predicted region ``L̃`` and of the object model ``O_m``. **[decision]**
   (``drift``) when the test fails at the prediction it is made again at the region's own box:
   a region of the model's size and colours there is the object, the prediction having slid
   off it.
6. **Intuitionistic entropy** (Eq. 4.14–4.22) when ``RÕ > Th_O`` or several tracks claim one
   region: every granule of the region is resolved between the claiming tracks (and the
   background) by ``EI = (NRE + e^NPE)/(e + 1)`` (SPEC §4.6), with ``NRE = −e·RO·ln RO``,
   ``RO`` from the overlapping cardinality of the model, ``NPO = P'/P`` (share of the last ``P``
   models containing the granule), ``NPR = NPO·|l̃ ∩ L̃|/|l̃|`` and ``NPE = −e·NPR·ln NPR``; a
   granule joins the object when ``EI_B > EI_O`` (``complement="recompute"`` recomputes NRE/NPE
   for the granule put in the background; ``"one-minus"`` uses ``1 − EI_O``).
7. **Identities.** A track whose object is not seen while its predicted location is hidden is
   ``occluded``: its box keeps moving with the prediction and it keeps its id; it ends after
   ``max_missing`` frames without support (default 20: the demo scene's walkers are out of
   sight for up to 17 frames behind its pillar). **[decision]** A moving track that "stops"
   for one frame (no region, its last place still alike) and coasts on the next was missed
   going behind something: that stop's zero step is replaced by the step predicted at it
   (:meth:`NRFTTracker._undo_stop`), so it coasts at its own speed. "Still alike" is
   ``RÕ ≤ Th_O / 2``, or up to the track's own ``RÕ`` where it was last seen (``alike="own"``,
   default: compressed video's colour noise); with ``stop_off`` (the granular preset's 0.3)
   also at least that share of its last region's pixels still off the background (a place
   the object left is background again, whatever its colours). A stopped track inside a
   confirmed track twice its size is a piece of that object and ends
   (:meth:`NRFTTracker._drop_fragments`).
"""

from granvid.track.nrft.config import NRFTConfig
from granvid.track.nrft.entropy import intuitionistic_entropy
from granvid.track.nrft.filter import NRSFilter
from granvid.track.nrft.tracker import NRFTTracker

__all__ = ["NRFTConfig", "NRFTTracker", "NRSFilter", "intuitionistic_entropy"]
