"""What a written figure must be: a PNG that decodes to a real picture, not merely a large file."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def assert_is_picture(path: str | Path, min_size: int = 100, min_colours: int = 20) -> np.ndarray:
    """Decode ``path`` as PNG; assert it is at least ``min_size`` px a side and shows ``min_colours`` colours."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path), format="png")
    assert img.ndim == 3 and min(img.shape[:2]) >= min_size, img.shape
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) >= min_colours, f"{path}: only {len(colours)} colours"
    return img
