"""The target: the clicked pixel, optionally tracked by normalised cross-correlation.

A square template of side `2 half_size_px + 1` is cut around the click. Template and
search window are smoothed first (Gaussian, `blur_sigma_px`): a fine texture (a 1 px
ink line) moved by a fraction of a pixel changes its pixels wholesale, and without the
blur the score of the right placement drops from 1.0 to 0.8 after a 0.5 px move. Each frame
`cv2.matchTemplate(TM_CCOEFF_NORMED)` scores every placement in a window of
`search_radius_px` around the last position; the best score `s` in [-1, 1] is the
confidence and the peak is refined to sub-pixel by a parabola through its
neighbours, `d = (s_- - s_+) / (2 (s_- - 2 s_0 + s_+))` per axis. Below `min_score`
the target is lost; the next frames search the whole image until it is found.
The template is never updated (no drift).

With `clean_score` (a target the gripper will cover, e.g. the object it reaches for), only
a clean match (`s >= clean_score`) moves the target: a partly covered patch scores lower
and its peak slides with the occluder, so below `clean_score` the target holds its last
clean position (not found) and the search stays in the window around it, never the
whole image (a target that cannot teleport is not re-found on the hand).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from qpservo.errors import InvalidInputError
from qpservo.perception.image import luminance, validate_image


@dataclass(frozen=True, eq=False)
class TargetObservation:
    """Where the target is in one image.

    Attributes:
        found: matched with `score >= min_score`.
        px: (u, v) of the clicked point [px] (the last known one when lost).
        score: NCC of the best match in [-1, 1] (1 for an untracked click).
        reason: why it is lost ("" when found).
    """

    found: bool
    px: np.ndarray
    score: float
    reason: str = ""


def _parabola(sm: float, s0: float, sp: float) -> float:
    den = sm - 2.0 * s0 + sp
    return 0.0 if den >= 0.0 else float(np.clip(0.5 * (sm - sp) / den, -0.5, 0.5))


MIN_TEMPLATE_STD = 3.0
"""A template flatter than this (grey-level standard deviation) matches anywhere: refused."""


class TargetTracker:
    """Follow a clicked pixel from frame to frame in one camera.

    Args:
        image: the image the click was made in (rgb8 or mono8).
        click_px: (u, v) of the click [px], inside the image.
        half_size_px: template half-size [px].
        blur_sigma_px: Gaussian smoothing of template and window before matching [px] (0: none).
        search_radius_px: largest motion between frames [px].
        min_score: NCC below which the target is lost.
        clean_score: if given, NCC below which the target holds its last clean position
            (partly covered) and the search stays local (see the module docstring).

    Raises:
        InvalidInputError: bad image, click outside it, or too close to the border.
    """

    def __init__(
        self, image: np.ndarray, click_px: tuple[float, float] | np.ndarray,
        half_size_px: int = 12, search_radius_px: int = 40, min_score: float = 0.7,
        clean_score: float | None = None, blur_sigma_px: float = 1.0,
    ) -> None:
        image = validate_image(image)
        click = np.asarray(click_px, dtype=float)
        if click.shape != (2,) or not np.all(np.isfinite(click)):
            raise InvalidInputError(f"click_px must be two finite numbers (u, v), got {click_px!r}")
        H, W = image.shape[:2]
        h = int(half_size_px)
        if clean_score is not None and not min_score <= clean_score < 1.0:
            raise InvalidInputError(f"need min_score <= clean_score < 1, got {min_score}, {clean_score}")
        if h < 2 or search_radius_px < 1 or not 0.0 < min_score < 1.0 or not 0.0 <= blur_sigma_px <= h / 2:
            raise InvalidInputError(
                "need half_size_px >= 2, search_radius_px >= 1, 0 < min_score < 1 and 0 <= blur_sigma_px <= "
                f"half_size_px / 2, got {half_size_px}, {search_radius_px}, {min_score}, {blur_sigma_px}"
            )
        ui, vi = round(click[0]), round(click[1])
        if not (h <= ui < W - h and h <= vi < H - h):
            raise InvalidInputError(
                f"click ({click[0]:.1f}, {click[1]:.1f}) must be at least {h} px inside the "
                f"{W}x{H} image"
            )
        self.half_size_px, self.search_radius_px, self.min_score = h, int(search_radius_px), min_score
        self.clean_score = clean_score
        self.blur_sigma_px = float(blur_sigma_px)
        self.template = self._smoothed(image, ui - h, vi - h, ui + h + 1, vi + h + 1)
        if float(np.std(self.template)) < MIN_TEMPLATE_STD:
            raise InvalidInputError(
                f"the clicked patch at ({click[0]:.1f}, {click[1]:.1f}) has no texture to track "
                f"(grey-level spread {np.std(self.template):.2f} < {MIN_TEMPLATE_STD})"
            )
        self._offset = click - np.array([ui, vi], float)  # click within its template centre pixel
        self.shape = image.shape
        self.last = TargetObservation(True, click.copy(), 1.0)

    def update(self, image: np.ndarray) -> TargetObservation:
        """Find the target in the next image (same size and kind as the first)."""
        image = validate_image(image)
        if image.shape != self.shape:
            raise InvalidInputError(f"image shape must stay {self.shape}, got {image.shape}")
        H, W = image.shape[:2]
        h, r = self.half_size_px, self.search_radius_px
        if self.last.found or self.clean_score is not None:
            c = np.round(self.last.px - self._offset).astype(int)
            u0, v0 = max(c[0] - r - h, 0), max(c[1] - r - h, 0)
            u1, v1 = min(c[0] + r + h + 1, W), min(c[1] + r + h + 1, H)
        else:
            u0, v0, u1, v1 = 0, 0, W, H
        if v1 - v0 <= 2 * h or u1 - u0 <= 2 * h:
            obs = TargetObservation(False, self.last.px, -1.0, "target window left the image")
            self.last = obs
            return obs
        scores = cv2.matchTemplate(self._smoothed(image, u0, v0, u1, v1), self.template, cv2.TM_CCOEFF_NORMED)
        _, best, _, (bx, by) = cv2.minMaxLoc(scores)
        threshold = self.min_score if self.clean_score is None else self.clean_score
        if not best >= threshold:
            obs = TargetObservation(False, self.last.px, float(best),
                                    f"best match {best:.2f} < {threshold} (occluded or gone)")
            self.last = obs
            return obs
        du = dv = 0.0
        if 0 < bx < scores.shape[1] - 1:
            du = _parabola(scores[by, bx - 1], scores[by, bx], scores[by, bx + 1])
        if 0 < by < scores.shape[0] - 1:
            dv = _parabola(scores[by - 1, bx], scores[by, bx], scores[by + 1, bx])
        px = np.array([u0 + bx + h + du, v0 + by + h + dv]) + self._offset
        obs = TargetObservation(True, px, float(best))
        self.last = obs
        return obs

    def _smoothed(self, image: np.ndarray, u0: int, v0: int, u1: int, v1: int) -> np.ndarray:
        """The luminance of `image[v0:v1, u0:u1]` after the Gaussian blur, computed with its
        surroundings (no border effect inside the image); only that region is converted."""
        if self.blur_sigma_px == 0.0:
            return luminance(image[v0:v1, u0:u1]).copy()
        m = int(np.ceil(3.0 * self.blur_sigma_px))
        H, W = image.shape[:2]
        a, b = max(u0 - m, 0), max(v0 - m, 0)
        region = luminance(image[b : min(v1 + m, H), a : min(u1 + m, W)]).astype(np.float32)
        blurred = cv2.GaussianBlur(region, (2 * m + 1, 2 * m + 1), self.blur_sigma_px)
        return blurred[v0 - b : v1 - b, u0 - a : u1 - a]
