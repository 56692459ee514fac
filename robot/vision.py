"""Colour-blob detection in a camera frame, as the SoftArm's vision (Schulten & Zeller Fig. 9).

The real system received JPEG frames from its frame grabber, decoded them,
separated one colour (red for the gripper), thresholded and took the centre of
mass of the remaining pixels.  Here: JPEG round trip with OpenCV, colour
separation in HSV (hue within ``hue_half_width_deg`` of ``hue_centre_deg``,
saturation and value above their thresholds), and the centroid from the binary
mask's image moments,

    u = m10 / m00 + 1/2,   v = m01 / m00 + 1/2,

the ``+1/2`` converting OpenCV's integer pixel indices to the pixel-centre
convention of :mod:`cortexsim.robot.cameras` (pixel ``(j, i)`` is centred at
``(j + 1/2, i + 1/2)``).  A blob with fewer than ``min_area`` pixels, or one
touching the image border (the object partly out of view, where the centroid
would be biased), is reported as not visible: ``(nan, nan)``.

Objects (the blue cylinder or bar) are found the same way with another hue
(:data:`BLUE`); their *orientation* in the image is the principal axis of the
blob, from the second central moments,

    alpha = 1/2 atan2(2 mu11, mu20 - mu02)   (radians, modulo pi),

measured from the image's u axis towards v (down), and the elongation
``sqrt(l1 / l2)`` of the two eigenvalues of the moment matrix (1 for a round blob,
where the angle means nothing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from cortexsim.errors import ConfigError


@dataclass(frozen=True)
class ColourThreshold:
    """HSV thresholds of one colour code: hue within ``hue_half_width_deg`` of ``hue_centre_deg``.

    Hues are in degrees on the 0..360 circle (red 0, green 120, blue 240); the
    interval may wrap around 0.  OpenCV's 8-bit hue is half of that (0..179).
    """

    hue_centre_deg: float = 0.0
    hue_half_width_deg: float = 20.0
    min_saturation: int = 120
    min_value: int = 60
    min_area: int = 6

    def __post_init__(self) -> None:
        if not 0.0 < self.hue_half_width_deg <= 180.0:
            raise ConfigError("vision.hue_half_width_deg",
                              f"must be in (0, 180] degrees, got {self.hue_half_width_deg!r}")
        if not math.isfinite(self.hue_centre_deg):
            raise ConfigError("vision.hue_centre_deg", f"must be finite, got {self.hue_centre_deg!r}")
        for name in ("min_saturation", "min_value"):
            v = getattr(self, name)
            if not 0 <= v <= 255:
                raise ConfigError(f"vision.{name}", f"must be in [0, 255], got {v!r}")
        if self.min_area < 1:
            raise ConfigError("vision.min_area", f"must be >= 1 pixel, got {self.min_area!r}")

    @classmethod
    def from_preset(cls, vision: dict, hue_centre_deg: float = 0.0) -> "ColourThreshold":
        """Thresholds from a preset's ``[vision]`` table (hue centre given separately)."""
        return cls(hue_centre_deg, vision["hue_half_width_deg"], vision["min_saturation"],
                   vision["min_value"], vision["min_area"])


class RedThreshold(ColourThreshold):
    """The gripper's red colour code (hue centred on 0; the preset's ``[vision]`` table)."""

    def __init__(self, hue_half_width_deg: float = 20.0, min_saturation: int = 120, min_value: int = 60,
                 min_area: int = 6):
        super().__init__(0.0, hue_half_width_deg, min_saturation, min_value, min_area)

    @classmethod
    def from_preset(cls, vision: dict) -> "RedThreshold":
        return cls(vision["hue_half_width_deg"], vision["min_saturation"], vision["min_value"],
                   vision["min_area"])


#: The blue of the object to grasp (material ``target``, rgb 0.15 0.35 0.85: hue 225 deg).
BLUE = ColourThreshold(hue_centre_deg=225.0, hue_half_width_deg=25.0, min_saturation=100, min_value=50,
                       min_area=6)
RED = RedThreshold()


@dataclass(frozen=True)
class Detection:
    u: float
    v: float
    area: int
    visible: bool


@dataclass(frozen=True)
class ObjectDetection:
    """Centroid, principal-axis angle (rad, modulo pi, from u towards v) and elongation of a blob."""

    u: float
    v: float
    angle: float
    elongation: float
    area: int
    visible: bool


def jpeg_round_trip(rgb: np.ndarray, quality: int = 90) -> np.ndarray:
    """Encode an RGB frame as JPEG and decode it again (the frame grabber's path)."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("OpenCV failed to JPEG-encode a frame")
    return cv2.cvtColor(cv2.imdecode(buf, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def colour_mask(rgb: np.ndarray, threshold: ColourThreshold) -> np.ndarray:
    """Boolean mask of the pixels of one colour code (hue interval on the circle)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB frame, got {rgb.shape} {rgb.dtype}")
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    hue = hsv[..., 0].astype(np.float64) * 2.0  # degrees
    sat, val = hsv[..., 1], hsv[..., 2]
    dist = np.abs((hue - threshold.hue_centre_deg + 180.0) % 360.0 - 180.0)
    return (dist <= threshold.hue_half_width_deg) & (sat >= threshold.min_saturation) & \
        (val >= threshold.min_value)


def red_mask(rgb: np.ndarray, threshold: ColourThreshold = RED) -> np.ndarray:
    """Boolean mask of red pixels (``|hue| <= hue_half_width_deg``, wrapping around 0)."""
    return colour_mask(rgb, threshold)


def blue_mask(rgb: np.ndarray, threshold: ColourThreshold = BLUE) -> np.ndarray:
    """Boolean mask of the object's blue pixels."""
    return colour_mask(rgb, threshold)


def _touches_border(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def blob_centroid(mask: np.ndarray, min_area: int = 6) -> Detection:
    """Centre of mass of a binary mask from its image moments (pixel-centre convention)."""
    area = int(np.count_nonzero(mask))
    if area < min_area or _touches_border(mask):
        return Detection(float("nan"), float("nan"), area, False)
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    return Detection(m["m10"] / m["m00"] + 0.5, m["m01"] / m["m00"] + 0.5, area, True)


def blob_orientation(mask: np.ndarray, min_area: int = 6) -> ObjectDetection:
    """Centroid, principal-axis angle and elongation of a binary mask (image moments)."""
    area = int(np.count_nonzero(mask))
    nan = float("nan")
    if area < min_area or _touches_border(mask):
        return ObjectDetection(nan, nan, nan, nan, area, False)
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    mu20, mu02, mu11 = m["mu20"] / m["m00"], m["mu02"] / m["m00"], m["mu11"] / m["m00"]
    angle = 0.5 * math.atan2(2.0 * mu11, mu20 - mu02)
    spread = math.hypot(0.5 * (mu20 - mu02), mu11)
    l1, l2 = 0.5 * (mu20 + mu02) + spread, 0.5 * (mu20 + mu02) - spread
    elongation = math.sqrt(l1 / l2) if l2 > 0 else float("inf")
    return ObjectDetection(m["m10"] / m["m00"] + 0.5, m["m01"] / m["m00"] + 0.5, angle, elongation,
                           area, True)


def locate_gripper(frame: np.ndarray, threshold: ColourThreshold = RED) -> Detection:
    """Gripper centroid in an (already JPEG-decoded) RGB frame."""
    return blob_centroid(colour_mask(frame, threshold), threshold.min_area)


def locate_object(frame: np.ndarray, threshold: ColourThreshold = BLUE) -> ObjectDetection:
    """The blue object's centroid and principal axis in an (already JPEG-decoded) RGB frame.

    Only the largest connected component counts (stray pixels of JPEG ringing
    elsewhere in the frame would otherwise pull the centroid and the axis).
    """
    mask = colour_mask(frame, threshold)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n > 2:
        biggest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        mask = labels == biggest
    return blob_orientation(mask, threshold.min_area)
