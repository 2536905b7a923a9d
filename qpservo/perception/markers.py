"""Fingertip marker blobs: candidate search and sub-pixel measurement of one blob.

A marker is a bright emissive sphere of radius `R` [m] at depth `Z` [m]; it images as
a near-circular disc of radius `r = f R / Z` [px] whose centroid is the projection of
the sphere centre to within `~ r^2 |x| / (f Z)`, negligible here. Measurement:

    bg   = median of the response on the border of a window around the blob
    mask = connected pixels with resp > bg + (peak - bg) / 2
    w    = clip((resp - bg) / (peak - bg), 0, 1) on the mask dilated by 1 px
    centre = sum(w x) / sum(w)                     (intensity-weighted centroid) [px]
    elongation = sqrt(l_min / l_max) of the mask's second moments (1 for a disc)

A blob touching its window or the image border is rejected (cut off: its centroid
would be biased).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from qpservo.perception.image import marker_response


@dataclass(frozen=True)
class MarkerParams:
    """What a fingertip marker looks like in an image.

    Attributes:
        min_radius_px, max_radius_px: accepted blob radius sqrt(area / pi) [px].
        min_response_rgb, min_response_mono: least blob response (yellowness for
            rgb8, brightness for mono8) [0-255].
        min_contrast: least (blob response - surround response) [0-255].
        dark_ratio: surround pixels darker than this fraction of the blob's
            luminance count as dark (the black fingers).
        coarse_scale: the full-frame search runs on the image scaled by this.
    """

    min_radius_px: float = 2.2
    max_radius_px: float = 14.0
    min_response_rgb: int = 100
    min_response_mono: int = 150
    min_contrast: float = 60.0
    dark_ratio: float = 0.6
    coarse_scale: float = 0.5


@dataclass(frozen=True)
class MarkerBlob:
    """One measured candidate marker.

    Attributes:
        centre_px: (u, v) intensity-weighted centroid in full-image pixels.
        radius_px: sqrt(area / pi) of the thresholded blob [px].
        elongation: sqrt(l_min / l_max) of its second moments, 1 for a disc.
        contrast: mean blob response minus the surround's median response [0-255].
        dark_fraction: fraction of the surrounding ring darker than
            `dark_ratio` times the blob's luminance (mono8; None in rgb8, where the
            detector does not need it: yellowness sets a marker apart).
        area_px: thresholded blob area [px^2].
        support_response: the response on the blob (dilated by 1 px), 0 elsewhere,
            over the measurement window (float32).
        level: the half level between surround and peak.
        window_origin: (u0, v0) of the window in the image [px].
    """

    centre_px: np.ndarray
    radius_px: float
    elongation: float
    contrast: float
    dark_fraction: float | None
    area_px: float
    support_response: np.ndarray
    level: float
    window_origin: tuple[int, int]

    def outline_px(self, upsample: int = 4) -> np.ndarray:
        """(N, 2) sub-pixel outline: the half-level contour of the response upsampled
        `upsample` times (bilinear) [px]."""
        big = cv2.resize(self.support_response, None, fx=upsample, fy=upsample,
                         interpolation=cv2.INTER_LINEAR)
        contours, _ = cv2.findContours((big > self.level).astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_NONE)
        if not contours:
            return np.zeros((0, 2))
        outline = max(contours, key=cv2.contourArea).reshape(-1, 2).astype(float)
        return (outline + 0.5) / upsample - 0.5 + np.array(self.window_origin, float)


def fit_outer_arc(blob: MarkerBlob, towards_px: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Centre and radius [px] of the circle through the blob's outline facing away from
    `towards_px` (the other fingertip).

    The finger pad hides the inner rim of the sphere, which biases the centroid
    outwards by up to ~r/3; the outer arc is the sphere's true silhouette. Least
    squares (Kasa): |x|^2 = 2 c . x + (r^2 - |c|^2) over outline points x with
    (x - centroid) . n < 0, n the unit vector towards the other fingertip.
    """
    n = np.asarray(towards_px, float) - blob.centre_px
    norm = math.hypot(n[0], n[1])
    if norm < 1e-9:
        return None
    outline = blob.outline_px()
    s = (outline - blob.centre_px) @ (n / norm)
    pts = outline[s < 0.0]
    if len(pts) < 6:
        return None
    circle = kasa_circle(pts)
    if circle is None or math.dist(circle[0], blob.centre_px) > blob.radius_px:
        return None
    return circle


def kasa_circle(pts: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The least-squares circle |x|^2 = 2 c . x + (r^2 - |c|^2) through points `pts` (N, 2)
    (Kasa), solved about their mean m (the same least-squares problem, well conditioned):
    with y = x - m, S = sum y y^T and t = sum |y|^2 y,

        c = m + S^-1 t / 2,    r^2 = sum |y|^2 / N + |c - m|^2.

    None when the points are collinear (S singular) or r^2 <= 0."""
    m = pts.mean(axis=0)
    y = pts - m
    yy = (y * y).sum(axis=1)
    sxx, sxy, syy = float(y[:, 0] @ y[:, 0]), float(y[:, 0] @ y[:, 1]), float(y[:, 1] @ y[:, 1])
    tx, ty = float(yy @ y[:, 0]), float(yy @ y[:, 1])
    det = sxx * syy - sxy * sxy
    if not det > 1e-12 * max(sxx * syy, 1e-300):
        return None
    cx, cy = 0.5 * (syy * tx - sxy * ty) / det, 0.5 * (sxx * ty - sxy * tx) / det
    r2 = float(yy.mean()) + cx * cx + cy * cy
    if not r2 > 0.0:
        return None
    return np.array([m[0] + cx, m[1] + cy]), math.sqrt(r2)


def threshold_for(image: np.ndarray, params: MarkerParams) -> int:
    """The response threshold for this image kind (rgb8 or mono8)."""
    return params.min_response_rgb if image.ndim == 3 else params.min_response_mono


def find_candidates(
    image: np.ndarray, params: MarkerParams, roi: tuple[int, int, int, int] | None = None
) -> list[tuple[float, float, float]]:
    """Coarse candidate blobs `(u, v, radius_px)` in full-image pixels.

    rgb8: without `roi` the whole image is searched at `coarse_scale`; with
    `roi = (u0, v0, u1, v1)` (half-open, full-image pixels) that window is searched
    at full resolution. mono8 is always searched at full resolution (see `_mono_mask`).
    """
    if image.ndim == 2:
        return _mono_candidates(image, params, roi)
    if roi is None:
        s = params.coarse_scale
        small = cv2.resize(image, None, fx=s, fy=s, interpolation=cv2.INTER_AREA)
        offset = (0.0, 0.0)
    else:
        s = 1.0
        u0, v0, u1, v1 = roi
        small = np.ascontiguousarray(image[v0:v1, u0:u1])
        offset = (float(u0), float(v0))
    if small.size == 0:
        return []
    resp = marker_response(small)
    # the coarse image blurs small blobs: accept half the full-resolution response
    level = threshold_for(image, params) * (0.5 if s < 1.0 else 1.0)
    _, mask = cv2.threshold(resp, level, 255, cv2.THRESH_BINARY)
    return _blobs_of(mask, params, s, offset)


def _mono_mask(gray: np.ndarray, params: MarkerParams) -> np.ndarray:
    """Pixels that may belong to a marker in a mono8 image (255) [0-255 levels].

        mask = (I >= min_response_mono) & (I - open_k(I) >= min_contrast),  k = 2 r_max + 1

    Brightness alone also takes white links and a bright wall; the white top-hat alone
    also takes the mid-grey background between two black fingers (a gap narrower than
    `k` is "brighter than its surround" too), which then merges with the marker into a
    blob too big to be one. Both together keep small, bright, isolated discs. Full
    resolution: at half scale a 3 px marker beside a black finger blurs below threshold.
    """
    k = int(2 * np.ceil(params.max_radius_px) + 1)
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))
    tophat = cv2.morphologyEx(gray, cv2.MORPH_TOPHAT, kernel)
    bright = gray >= params.min_response_mono
    return ((tophat >= params.min_contrast) & bright).astype(np.uint8) * 255


def _mono_candidates(
    gray: np.ndarray, params: MarkerParams, roi: tuple[int, int, int, int] | None
) -> list[tuple[float, float, float]]:
    offset = (0.0, 0.0)
    if roi is not None:
        u0, v0, u1, v1 = roi
        gray = np.ascontiguousarray(gray[v0:v1, u0:u1])
        offset = (float(u0), float(v0))
    if gray.size == 0:
        return []
    return _blobs_of(_mono_mask(gray, params), params, 1.0, offset)


def _blobs_of(
    mask: np.ndarray, params: MarkerParams, scale: float, offset: tuple[float, float]
) -> list[tuple[float, float, float]]:
    """`(u, v, radius_px)` of each mask blob small enough to be a marker (full-image px)."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out: list[tuple[float, float, float]] = []
    for contour in contours:
        x, y, w, h = cv2.boundingRect(contour)
        if max(w, h) > 2.5 * params.max_radius_px * scale:
            continue  # too big for a marker (a link, a wall)
        u = (x + 0.5 * (w - 1) + 0.5) / scale - 0.5 + offset[0]
        v = (y + 0.5 * (h - 1) + 0.5) / scale - 0.5 + offset[1]
        out.append((float(u), float(v), float(0.5 * max(w, h) / scale)))
    return out


_SQUARE_3 = np.ones((3, 3), np.uint8)
_SQUARE_5 = np.ones((5, 5), np.uint8)


def measure_blob(
    image: np.ndarray, u: float, v: float, radius_px: float, params: MarkerParams
) -> MarkerBlob | None:
    """Measure the blob near pixel (u, v); None if it is cut off, too small or too faint.

    A few dozen small-array operations per blob, so each is the cheapest exact one: the
    border median by a sort, the blob's label by a bincount, the 2x2 covariance's
    eigenvalues in closed form, means by `cv2.mean` over a mask.
    """
    H, W = image.shape[:2]
    half = math.ceil(2.0 * max(radius_px, params.min_radius_px) + 3)
    ui, vi = round(u), round(v)
    u0, v0 = max(ui - half, 0), max(vi - half, 0)
    u1, v1 = min(ui + half + 1, W), min(vi + half + 1, H)
    crop = image[v0:v1, u0:u1]
    if crop.shape[0] < 5 or crop.shape[1] < 5:
        return None
    resp = marker_response(crop).astype(np.float32)
    border = np.sort(np.concatenate([resp[0], resp[-1], resp[1:-1, 0], resp[1:-1, -1]]))
    bg = 0.5 * (float(border[(len(border) - 1) // 2]) + float(border[len(border) // 2]))  # the median
    cu, cv_ = min(max(ui - u0, 0), crop.shape[1] - 1), min(max(vi - v0, 0), crop.shape[0] - 1)
    # the peak near the coarse centre, not a neighbour's
    r0 = max(1, round(radius_px))
    near = (slice(max(cv_ - r0, 0), cv_ + r0 + 1), slice(max(cu - r0, 0), cu + r0 + 1))
    peak = float(resp[near].max())
    if peak < threshold_for(image, params) or peak - bg < params.min_contrast:
        return None
    level = bg + 0.5 * (peak - bg)
    _n, labels, stats, _ = cv2.connectedComponentsWithStats((resp > level).view(np.uint8), connectivity=8)
    counts = np.bincount(labels[near].ravel())
    counts[0] = 0  # the background
    if counts.max() == 0:
        return None
    lab = int(np.argmax(counts))
    x, y, w, h, area = (int(c) for c in stats[lab])
    if x == 0 or y == 0 or x + w == crop.shape[1] or y + h == crop.shape[0]:
        return None  # touches the window (too big) or the image border (cut off)
    radius = math.sqrt(area / math.pi)
    if not params.min_radius_px <= radius <= params.max_radius_px:
        return None
    blob = (labels == lab).view(np.uint8)
    elongation = _elongation(cv2.moments(blob, binaryImage=True))
    support = cv2.dilate(blob, _SQUARE_3)
    wgt = resp - bg  # float32, in place from here: clip((resp - bg) / (peak - bg), 0, 1) * support
    wgt /= peak - bg
    np.maximum(wgt, 0.0, out=wgt)
    np.minimum(wgt, 1.0, out=wgt)
    wgt *= support
    mw = cv2.moments(wgt)
    cu_f, cv_f = mw["m10"] / mw["m00"] + u0, mw["m01"] / mw["m00"] + v0
    dark = None if image.ndim == 3 else _dark_fraction(crop, blob, (u0, v0), (cu_f, cv_f), radius, params.dark_ratio)
    contrast = cv2.mean(resp, blob)[0] - bg
    return MarkerBlob(np.array([cu_f, cv_f]), radius, elongation, contrast, dark, float(area),
                      resp * support, level, (u0, v0))


def _dark_fraction(gray: np.ndarray, blob: np.ndarray, origin: tuple[int, int], centre: tuple[float, float],
                   radius: float, dark_ratio: float) -> float:
    """Fraction of the ring around `blob` (outside it dilated by 2 px, within 2.5 r + 1.5 px of
    its `centre`) darker than `dark_ratio` x the blob's mean; `gray` and `blob` are the window
    at `origin` (u0, v0) [px]."""
    blob_gray = cv2.mean(gray, blob)[0]
    dx2 = (np.arange(gray.shape[1]) + origin[0] - centre[0]) ** 2
    dy2 = (np.arange(gray.shape[0]) + origin[1] - centre[1]) ** 2
    ring = (cv2.dilate(blob, _SQUARE_5) == 0) & (dx2[None, :] + dy2[:, None] <= (2.5 * radius + 1.5) ** 2)
    n_ring = np.count_nonzero(ring)
    return np.count_nonzero(ring & (gray < dark_ratio * blob_gray)) / n_ring if n_ring else 0.0


def _elongation(m: dict[str, float]) -> float:
    """sqrt(l_min / l_max) of the second central moments `m` (cv2.moments), with the
    eigenvalues of [[a, b], [b, c]] in closed form: (a + c) / 2 -+ sqrt(((a - c) / 2)^2 + b^2)."""
    a, b, c = m["mu20"] / m["m00"], m["mu11"] / m["m00"], m["mu02"] / m["m00"]
    spread = math.hypot(0.5 * (a - c), b)
    lo, hi = 0.5 * (a + c) - spread, 0.5 * (a + c) + spread
    return math.sqrt(max(lo, 0.0) / hi) if hi > 0 else 0.0
