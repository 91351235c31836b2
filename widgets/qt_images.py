"""numpy images into Qt: :func:`numpy_to_qimage`."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QImage


def numpy_to_qimage(image: np.ndarray) -> QImage:
    """Copy a uint8 image, shape (H, W) grey or (H, W, 3) RGB, into a QImage.

    Parameters
    ----------
    image : ndarray, uint8, shape (H, W) or (H, W, 3)
        Grey levels or RGB (not BGR) pixels.

    Returns
    -------
    QImage
        An independent copy (safe to use after ``image`` changes, and off the GUI thread).
    """
    array = np.asarray(image)
    if array.dtype != np.uint8:
        raise ValueError(f"image must be uint8, got {array.dtype}")
    if array.ndim == 2:
        fmt = QImage.Format.Format_Grayscale8
    elif array.ndim == 3 and array.shape[2] == 3:
        fmt = QImage.Format.Format_RGB888
    else:
        raise ValueError(f"image must have shape (H, W) or (H, W, 3), got {array.shape}")
    array = np.ascontiguousarray(array)
    height, width = array.shape[:2]
    return QImage(array.data, width, height, array.strides[0], fmt).copy()


__all__ = ["numpy_to_qimage"]
