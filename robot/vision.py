"""Gripper detection in a camera frame, as the SoftArm's vision (seed Fig. 9).

The real system received JPEG frames from its frame grabber, decoded them,
separated one colour (red), thresholded and took the centre of mass of the
remaining pixels.  Here: JPEG round trip with OpenCV, red separation in HSV
(hue within ``hue_half_width_deg`` of 0, saturation and value above their
thresholds), and the centroid from the binary mask's image moments,

    u = m10 / m00 + 1/2,   v = m01 / m00 + 1/2,

the ``+1/2`` converting OpenCV's integer pixel indices to the pixel-centre
convention of :mod:`robot.cameras` (pixel ``(j, i)`` is centred at
``(j + 1/2, i + 1/2)``).  A blob with fewer than ``min_area`` pixels, or one
touching the image border (the gripper partly out of view, where the centroid
would be biased), is reported as not visible: ``(nan, nan)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class RedThreshold:
    """HSV thresholds of the gripper's colour code."""

    hue_half_width_deg: float = 20.0
    min_saturation: int = 120
    min_value: int = 60
    min_area: int = 6

    @classmethod
    def from_preset(cls, vision: dict) -> "RedThreshold":
        return cls(vision["hue_half_width_deg"], vision["min_saturation"], vision["min_value"],
                   vision["min_area"])


@dataclass(frozen=True)
class Detection:
    u: float
    v: float
    area: int
    visible: bool


def jpeg_round_trip(rgb: np.ndarray, quality: int = 90) -> np.ndarray:
    """Encode an RGB frame as JPEG and decode it again (the frame grabber's path)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("OpenCV failed to JPEG-encode a frame")
    return cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def red_mask(rgb: np.ndarray, threshold: RedThreshold = RedThreshold()) -> np.ndarray:
    """Boolean mask of red pixels.

    OpenCV's 8-bit hue runs 0..179 (2 degrees per step); red wraps around 0,
    so it is the union of ``[0, h]`` and ``[180 - h, 179]``.
    """
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    h = threshold.hue_half_width_deg / 2.0
    hue, sat, val = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    red_hue = (hue <= h) | (hue >= 180 - h)
    return red_hue & (sat >= threshold.min_saturation) & (val >= threshold.min_value)


def blob_centroid(mask: np.ndarray, min_area: int = 6) -> Detection:
    """Centre of mass of a binary mask from its image moments (pixel-centre convention)."""
    area = int(np.count_nonzero(mask))
    if area < min_area:
        return Detection(float("nan"), float("nan"), area, False)
    if mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any():
        return Detection(float("nan"), float("nan"), area, False)
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    return Detection(m["m10"] / m["m00"] + 0.5, m["m01"] / m["m00"] + 0.5, area, True)


def locate_gripper(frame: np.ndarray, threshold: RedThreshold = RedThreshold()) -> Detection:
    """Gripper centroid in an (already JPEG-decoded) RGB frame."""
    return blob_centroid(red_mask(frame, threshold), threshold.min_area)
