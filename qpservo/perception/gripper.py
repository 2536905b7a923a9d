"""The gripper feature from one image: two fingertip markers, their centre and angle.

Per camera (DESIGN.md, paper Eq. 9), with fingertip marker centres `f_a`, `f_b` [px]
ordered so that `f_b` is the one on the image's +u side:

    p*    = (f_a + f_b) / 2                          centre [px]
    theta = atan2(v_b - v, u_b - u)  in [-pi/2, pi/2)  angle of centre -> +u tip [rad]

The two markers are identical, so theta is defined modulo pi: it jumps by pi when
the fingers pass through vertical in the image, where it is -pi/2 (the convention of
`qpservo.geometry.line_angle`, the one the controller's features use).

Detection never answers confidently when unsure: each candidate blob must be a dark-
surrounded disc of plausible size, the two blobs must have nearly the same radius
(equal depth) and a separation a fingertip pair can have, and no second pair may
be nearly as good elsewhere. `found` is `confidence >= min_confidence`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from qpservo.errors import InvalidInputError
from qpservo.geometry import line_angle
from qpservo.perception.image import validate_image
from qpservo.perception.markers import (
    MarkerBlob,
    MarkerParams,
    find_candidates,
    fit_outer_arc,
    measure_blob,
)


@dataclass(frozen=True)
class DetectorParams:
    """Thresholds of the gripper detector (ramps: score 0 at the first value, 1 at the second).

    Attributes:
        marker: what one marker looks like.
        elongation_ramp_mono, elongation_ramp_rgb: blob roundness sqrt(l_min / l_max).
            A marker partly hidden by its finger pad is less round; in rgb8 its centre
            comes from the outer arc, in mono8 (no colour to tell a marker from a white
            link cut by the black hand) from the blob's centroid, and by default only
            nearly round blobs are accepted.
        uncut_elongation: rounder blobs use the centroid, less round ones the outer arc.
        visible_fraction_ramp: blob area / area of its outer-arc circle (rgb8).
        dark_fraction_ramp: fraction of the blob's surround that is dark (black finger).
        radius_ratio_ramp: r_small / r_large of the pair (both at about the same depth), rgb8:
            loose, as a marker partly hidden by its own finger (gripper yawed) looks
            smaller and yellowness already vouches for it.
        radius_ratio_ramp_mono: the same for mono8, where a marker cut by its finger is
            measured by its (smaller) visible blob. Atlas (`atlas.toml [perception]`)
            loosens it: its fingertip markers, 0.19 m apart at 0.5-0.8 m from the head
            cameras, differ in depth by up to ~20 %; the Panda keeps it tight (highlights
            on its white links are small bright blobs too).
        separation_range_r: accepted marker distance in marker radii (the Panda's
            fingertips are 4.7 to 13.6 radii apart in 3D; projection shortens it).
        min_confidence: `found` threshold.
        ambiguity_margin: a second pair within this much confidence of the best one,
            centred elsewhere, makes the answer ambiguous (not found).
        track_margin_px: the tracked search window extends this far around the last
            fingertips [px].
    """

    marker: MarkerParams = field(default_factory=MarkerParams)
    elongation_ramp_mono: tuple[float, float] = (0.72, 0.80)
    elongation_ramp_rgb: tuple[float, float] = (0.40, 0.55)
    uncut_elongation: float = 0.85
    visible_fraction_ramp: tuple[float, float] = (0.45, 0.60)
    dark_fraction_ramp: tuple[float, float] = (0.02, 0.08)
    radius_ratio_ramp: tuple[float, float] = (0.60, 0.75)
    radius_ratio_ramp_mono: tuple[float, float] = (0.80, 0.90)
    separation_range_r: tuple[float, float] = (2.5, 16.0)
    min_confidence: float = 0.5
    ambiguity_margin: float = 0.25
    track_margin_px: float = 40.0


@dataclass(frozen=True, eq=False)
class GripperDetection:
    """The gripper feature in one image.

    Attributes:
        found: both markers found with `confidence >= min_confidence`.
        fingertips_px: (2, 2) marker centres (u, v) [px], sorted by u (row 1 is the
            +u fingertip); None when not found.
        centre_px: (2,) p* = midpoint of the fingertips [px]; None when not found.
        angle_rad: theta in [-pi/2, pi/2) [rad]; None when not found.
        radius_px: mean marker radius [px] (0 when not found).
        confidence: in [0, 1].
        reason: why it was not found ("" when found).
        searched: "roi" or "full", the search that produced this answer.
    """

    found: bool
    fingertips_px: np.ndarray | None
    centre_px: np.ndarray | None
    angle_rad: float | None
    radius_px: float
    confidence: float
    reason: str = ""
    searched: str = "full"

    @staticmethod
    def not_found(reason: str, confidence: float = 0.0, searched: str = "full") -> GripperDetection:
        return GripperDetection(False, None, None, None, 0.0, confidence, reason, searched)


def detector_params(overrides: Mapping[str, Any] | None) -> DetectorParams:
    """`DetectorParams` with the named fields replaced (a robot TOML's `[perception]`
    table: ramps as two-element lists).

    Raises:
        InvalidInputError: an unknown field or a malformed value.
    """
    if not overrides:
        return DetectorParams()
    names = {f.name for f in fields(DetectorParams)} - {"marker"}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise InvalidInputError(f"unknown perception parameters {unknown}; expected some of {sorted(names)}")
    values: dict[str, Any] = {}
    for key, value in overrides.items():
        default = getattr(DetectorParams(), key)
        try:
            values[key] = (tuple(float(v) for v in value) if isinstance(default, tuple)
                           else float(value))
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"perception parameter {key} is malformed: {value!r}") from exc
        if isinstance(default, tuple) and len(values[key]) != len(default):
            raise InvalidInputError(f"perception parameter {key} needs {len(default)} values")
    return replace(DetectorParams(), **values)


def _ramp(x: float, lo_hi: tuple[float, float]) -> float:
    lo, hi = lo_hi
    return float(min(max((x - lo) / (hi - lo), 0.0), 1.0))


def _blob_score(b: MarkerBlob, color: bool, p: DetectorParams) -> float:
    """Roundness, and in mono8 a dark surround (the black finger). In rgb8 the yellowness
    already sets a marker apart, so it may stand in front of anything (the white links)."""
    if color:
        return _ramp(b.elongation, p.elongation_ramp_rgb)
    assert b.dark_fraction is not None  # measured on mono8
    return min(_ramp(b.elongation, p.elongation_ramp_mono), _ramp(b.dark_fraction, p.dark_fraction_ramp))


def _marker_centre(
    b: MarkerBlob, other: MarkerBlob, color: bool, p: DetectorParams
) -> tuple[np.ndarray, float, float] | None:
    """(centre [px], radius [px], score) of one marker of a pair, outer arc if cut."""
    if b.elongation >= p.uncut_elongation or not color:
        return b.centre_px, b.radius_px, 1.0
    arc = fit_outer_arc(b, other.centre_px)
    if arc is None:
        return None
    centre, radius = arc
    visible = b.area_px / (np.pi * radius**2)
    return centre, radius, _ramp(visible, p.visible_fraction_ramp)


def _evaluate_pair(
    a: MarkerBlob, b: MarkerBlob, color: bool, p: DetectorParams
) -> tuple[float, np.ndarray, float]:
    """(confidence, marker centres (2, 2) [px], mean radius [px]) of a candidate pair."""
    ma, mb = _marker_centre(a, b, color, p), _marker_centre(b, a, color, p)
    if ma is None or mb is None:
        return 0.0, np.zeros((2, 2)), 0.0
    (ca, ra, sa), (cb, rb, sb) = ma, mb
    radius = 0.5 * (ra + rb)
    sep_r = float(np.linalg.norm(ca - cb)) / radius
    lo, hi = p.separation_range_r
    if not lo <= sep_r <= hi:
        return 0.0, np.zeros((2, 2)), 0.0
    ratio = min(ra, rb) / max(ra, rb)
    conf = min(sa, sb, _ramp(ratio, p.radius_ratio_ramp if color else p.radius_ratio_ramp_mono))
    return conf, np.array([ca, cb]), radius


def feature_from_fingertips(fingertips_px: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(fingertips sorted by u, p* [px], theta [rad] in [-pi/2, pi/2)) from two fingertip pixels (2, 2)."""
    tips = np.asarray(fingertips_px, dtype=float)
    if tips[1, 0] < tips[0, 0] or (tips[1, 0] == tips[0, 0] and tips[1, 1] < tips[0, 1]):
        tips = tips[::-1].copy()
    centre = tips.mean(axis=0)
    return tips, centre, line_angle(tips[1, 0] - centre[0], tips[1, 1] - centre[1])


def _validate_hint(hint: GripperDetection | None) -> GripperDetection | None:
    if hint is None:
        return None
    if not isinstance(hint, GripperDetection):
        raise InvalidInputError(f"hint must be a GripperDetection or None, got {type(hint).__name__}")
    return hint if hint.found else None


def _roi(hint: GripperDetection, shape: tuple[int, ...], p: DetectorParams) -> tuple[int, int, int, int]:
    assert hint.fingertips_px is not None
    pad = p.track_margin_px + 3.0 * hint.radius_px
    lo = np.floor(hint.fingertips_px.min(axis=0) - pad).astype(int)
    hi = np.ceil(hint.fingertips_px.max(axis=0) + pad).astype(int) + 1
    return (max(lo[0], 0), max(lo[1], 0), min(hi[0], shape[1]), min(hi[1], shape[0]))


def _detect(
    image: np.ndarray, p: DetectorParams, roi: tuple[int, int, int, int] | None,
    hint: GripperDetection | None,
) -> GripperDetection:
    searched = "full" if roi is None else "roi"
    color = image.ndim == 3
    blobs: list[tuple[MarkerBlob, float]] = []
    for u, v, r in find_candidates(image, p.marker, roi):
        b = measure_blob(image, u, v, r, p.marker)
        if b is not None:
            s = _blob_score(b, color, p)
            if s > 0.0 and not any(np.linalg.norm(b.centre_px - o.centre_px) < 1.0 for o, _ in blobs):
                blobs.append((b, s))
    if len(blobs) < 2:
        return GripperDetection.not_found(
            f"{len(blobs)} marker-like blob(s), need 2 (occluded or out of view)", searched=searched
        )
    # (confidence, distance of the centre to the hint [px], marker centres, radius)
    pairs: list[tuple[float, float, np.ndarray, float]] = []
    for i in range(len(blobs)):
        for j in range(i + 1, len(blobs)):
            (a, sa), (b, sb) = blobs[i], blobs[j]
            conf, tips, radius = _evaluate_pair(a, b, color, p)
            conf = min(conf, sa, sb)
            if conf > 0.0:
                dist = 0.0
                if hint is not None and hint.centre_px is not None:
                    dist = float(np.linalg.norm(0.5 * (tips[0] + tips[1]) - hint.centre_px))
                pairs.append((conf, dist, tips, radius))
    if not pairs:
        return GripperDetection.not_found("no two blobs form a fingertip pair", searched=searched)
    # with a hint, prefer confident pairs nearest to it; otherwise the most confident
    if hint is not None:
        pairs.sort(key=lambda t: (t[0] < p.min_confidence, t[1]))
    else:
        pairs.sort(key=lambda t: -t[0])
    conf, dist, tips, radius = pairs[0]
    if conf < p.min_confidence:
        return GripperDetection.not_found(
            "best fingertip pair is not confident (marker partly hidden?)", conf, searched
        )
    centre = tips.mean(axis=0)
    for conf2, dist2, tips2, _ in pairs[1:]:
        if conf2 < p.min_confidence or np.linalg.norm(tips2.mean(axis=0) - centre) <= radius:
            continue
        rival = (dist2 - dist < 2.0 * radius) if hint else (conf2 > conf - p.ambiguity_margin)
        if rival:
            return GripperDetection.not_found("two plausible fingertip pairs (ambiguous)", conf, searched)
    tips, centre, angle = feature_from_fingertips(tips)
    return GripperDetection(True, tips, centre, angle, radius, conf, "", searched)


def detect_gripper(
    image: np.ndarray, hint: GripperDetection | None = None,
    params: DetectorParams | None = None,
) -> GripperDetection:
    """Find the two fingertip markers in an rgb8 or mono8 image.

    Args:
        image: uint8, HxW (mono8) or HxWx3 (rgb8).
        hint: the last detection in this camera; when found, the window around it
            is searched first at full resolution, then the whole image.
        params: detector thresholds (defaults: the Panda and Atlas yellow markers).

    Raises:
        InvalidInputError: bad image or hint.
    """
    image = validate_image(image)
    p = params or DetectorParams()
    h = _validate_hint(hint)
    if h is not None:
        det = _detect(image, p, _roi(h, image.shape, p), h)
        if det.found:
            return det
    return _detect(image, p, None, None)
