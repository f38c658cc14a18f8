"""``uvs track``: omega of designated landmarks in real images (a video file, a folder of
images or a camera), frame by frame, written to a run log that Foxglove and ``uvs replay``
show: every image, its omega and the tracked outlines over it."""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from uvs import __version__
from uvs.errors import UvsError
from uvs.layout import FeatureLayout
from uvs.records import Move
from uvs.rigs.contract import grey_of
from uvs.rigs.target import outline_of
from uvs.vision.extractor import designated_extractor

IMAGES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm")


def frames_of(source: str, limit: int | None = None) -> Iterator[np.ndarray]:
    """The frames of a video file, a folder of images (in name order) or a camera (a
    ``cv2.VideoCapture`` index); :class:`UvsError` naming SOURCE when it gives none."""
    path = Path(source)
    count = 0
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGES)
        if not files:
            raise UvsError(f"SOURCE: {source}: a folder with no image ({', '.join(IMAGES)})")
        for file in files[:limit]:
            image = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
            if image is None:
                raise UvsError(f"SOURCE: {file}: cannot read it as an image")
            yield image
        return
    if source.isdigit():
        capture = cv2.VideoCapture(int(source))
    elif path.is_file():
        capture = cv2.VideoCapture(str(path))
    else:
        raise UvsError(f"SOURCE: {source}: no such file or folder, nor a camera index")
    try:
        if not capture.isOpened():
            raise UvsError(f"SOURCE: {source}: OpenCV cannot open it as a video or camera")
        while limit is None or count < limit:
            ok, image = capture.read()
            if not ok:
                break
            count += 1
            yield image
    finally:
        capture.release()
    if count == 0:
        raise UvsError(f"SOURCE: {source}: no frame could be read")


@dataclass
class TrackSummary:
    frames: int = 0
    tracked: int = 0
    lost: int = 0
    first_lost: str = ""  # the first lost frame's reason
    seconds: float = 0.0

    def text(self) -> str:
        rate = f", {self.frames / self.seconds:.1f} frames/s" if self.seconds > 0 else ""
        return (f"frames: {self.frames}, tracked {self.tracked}, lost {self.lost}{rate}"
                + (f" (first lost: {self.first_lost})" if self.first_lost else ""))


class Track:
    """The landmarks ``masks`` designate in ``target`` (grey), tracked through frames."""

    def __init__(self, target: np.ndarray, masks: list[np.ndarray]):
        self.target, self.masks = target, masks
        self.features = designated_extractor(target, masks)
        self.layout = FeatureLayout.of("affine", len(masks))
        self.summary = TrackSummary()

    def moves(self, frames: Iterator[np.ndarray]) -> Iterator[Move]:
        """One record a frame (kind ``frame``; omega empty for a lost frame, its reason in
        the note), numbered from 1."""
        started = time.perf_counter()
        s = self.summary
        for image in frames:
            grey = grey_of(image, "SOURCE frame")
            if grey.shape != self.target.shape:
                raise UvsError(f"SOURCE: frame {s.frames + 1} is {grey.shape[1]} x "
                               f"{grey.shape[0]} px, the target image {self.target.shape[1]} x "
                               f"{self.target.shape[0]}")
            s.frames += 1
            meas = self.features.measure(grey)
            if meas:
                s.tracked += 1
            else:
                s.lost += 1
                s.first_lost = s.first_lost or f"frame {s.frames}: {meas.reason}"
            s.seconds = time.perf_counter() - started
            yield Move(s.frames, "frame", np.zeros(0), meas.omega if meas else np.zeros(0),
                       np.zeros(0), image=grey, note="" if meas else meas.reason,
                       outlines=tuple(self.features.outlines()) if meas else (),
                       features_note=getattr(self.features, "note", ""))

    def target_outlines(self) -> list[np.ndarray]:
        return [outline_of(m) for m in self.masks]


def track_metadata(source: str, target: str, landmarks: str, command_line: str
                   ) -> dict[str, str]:
    return {"uvs_version": __version__, "spec_name": f"track-{Path(source).stem or source}",
            "seed": "0", "method": "track", "calibrated": "false", "appearance": "affine",
            "robot": "none (uvs track)", "rig": "", "source": source, "target": target,
            "target_landmarks": landmarks, "command_line": command_line,
            "wall_clock_start": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
