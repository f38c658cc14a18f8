"""A rig's target view: the target image and where its landmarks are in it (designations), as
a label image (0 nothing, k landmark k) or as polygons in pixels."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from uvs.errors import UvsError

MAX_LANDMARKS = 64


class TargetError(UvsError):
    """A target image or designation that cannot be used: names the key."""


def read_grey(path: Path, key: str) -> np.ndarray:
    """An image file as grey uint8 (colour converted); :class:`TargetError` naming ``key``."""
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED) if path.is_file() else None
    if image is None:
        raise TargetError(f"{key}: cannot read {path} as an image")
    if image.dtype != np.uint8:
        image = cv2.convertScaleAbs(image, alpha=255.0 / max(float(image.max()), 1.0))
    if image.ndim == 3:
        code = cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY
        image = cv2.cvtColor(image, code)
    return image


def read_labels(path: Path, shape: tuple[int, int], key: str) -> list[np.ndarray]:
    """The boolean mask of each landmark 1..K of a label image of the target's ``shape``."""
    labels = cv2.imread(str(path), cv2.IMREAD_UNCHANGED) if path.is_file() else None
    if labels is None:
        raise TargetError(f"{key}: cannot read {path} as an image")
    if labels.ndim == 3:
        labels = labels[..., 0]
    if labels.shape != shape:
        raise TargetError(f"{key}: {path} is {labels.shape[1]} x {labels.shape[0]} px, the "
                          f"target image {shape[1]} x {shape[0]}")
    return masks_of(labels, key)


def masks_of(labels: np.ndarray, key: str) -> list[np.ndarray]:
    """Masks of the labels 1..K (each must mark a pixel, and not the whole image)."""
    top = int(labels.max())
    if top == 0:
        raise TargetError(f"{key}: no landmark (every pixel is 0)")
    if top > MAX_LANDMARKS:
        raise TargetError(f"{key}: label {top}: at most {MAX_LANDMARKS} landmarks")
    masks = []
    for k in range(1, top + 1):
        mask = labels == k
        if not mask.any():
            raise TargetError(f"{key}: label {k} marks no pixel (labels run 1..{top})")
        if mask.all():
            raise TargetError(f"{key}: label {k} covers the whole image")
        masks.append(mask)
    return masks


def polygon_masks(polygons: Sequence[Sequence[Sequence[float]]], shape: tuple[int, int],
                  key: str) -> list[np.ndarray]:
    """Masks of polygons given in target-image pixels."""
    labels = np.zeros(shape, np.uint16)
    for k, poly in enumerate(polygons, start=1):
        pts = np.round(np.asarray(poly, float) * 16).astype(np.int32)
        layer = np.zeros(shape, np.uint8)
        cv2.fillPoly(layer, [pts], 1, cv2.LINE_8, shift=4)
        if not layer.any():
            raise TargetError(f"{key}[{k - 1}]: the polygon covers no pixel of the "
                              f"{shape[1]} x {shape[0]} target image")
        labels[layer > 0] = k
    return masks_of(labels, key)


def label_image(masks: Sequence[np.ndarray]) -> np.ndarray:
    """Masks as one label image (0 nothing, k landmark k): uint8, uint16 past 255 landmarks."""
    labels = np.zeros(np.shape(masks[0]), np.uint8 if len(masks) < 256 else np.uint16)
    for k, mask in enumerate(masks, start=1):
        labels[np.asarray(mask, bool)] = k
    return labels


def label_png(masks: Sequence[np.ndarray]) -> bytes:
    """The label image of ``masks`` as PNG bytes (a log's ``target_labels.png``)."""
    ok, data = cv2.imencode(".png", label_image(masks))
    assert ok
    return data.tobytes()


def outline_of(mask: np.ndarray) -> np.ndarray:
    """(K, 2) outline of a designation, px (for drawing)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return np.zeros((0, 2))
    return max(contours, key=cv2.contourArea).reshape(-1, 2).astype(float)
