"""``uvs replay --verify``: recompute omega from what the log recorded and compare, one move at
a time as the log streams by."""

from __future__ import annotations

import numpy as np

from uvs.layout import PERSPECTIVE_GAIN
from uvs.log import LogData
from uvs.records import Move
from uvs.rigs.target import masks_of
from uvs.runs.run import look_of
from uvs.spec.file import load_yaml
from uvs.spec.schema import parse_spec
from uvs.vision.contours import ContourFeatures
from uvs.vision.extractor import contour_extractor, designated_extractor
from uvs.vision.projective import appearance_of
from uvs.vision.texture import TextureFeatures
from uvs.vision.tracking import TrackedContours
from uvs.world.sim import canvas_of, designations


class Verifier:
    """Largest difference between recorded omega and omega recomputed from the record.

    Contours: from the recorded images, measured from the recorded target image by the
    extractor the run used (:func:`~uvs.vision.extractor.contour_extractor`; in a realistic
    scene the tracker, taught with the landmarks' pixels in the target view).
    Points: from the recorded image points. Built from what the log holds before its moves
    (the spec, the target image or points); :meth:`add` each move, then :meth:`report`.
    """

    def __init__(self, data: LogData):
        self.data, self.worst, self.checked = data, 0.0, 0
        self.problem = ""
        self.features: ContourFeatures | TrackedContours | TextureFeatures | None = None
        self.tracked = False
        if not data.spec_text:
            self.problem = "the log holds no spec"
            return
        raw = load_yaml(data.spec_text, "spec.yaml")
        # projective appearance's px, py gain, as the run measured with (older logs: 2.5)
        self.gain = float(data.run.get("perspective_gain", PERSPECTIVE_GAIN))
        if data.run.get("rig") is not None:  # a rig run or uvs track: the run says its features
            self._designated(data, data.run.get("features", "contours"),
                             data.run.get("appearance", "affine"))
            return
        if isinstance(raw, dict) and raw.get("features") == "texture":
            self._designated(data, "texture", str(raw.get("appearance", "affine")))
            return
        spec = parse_spec(data.spec_text, "spec.yaml")
        self.width = spec.camera.resolution[0]
        self.appearance = spec.appearance
        self.contours = spec.features == "contours"
        if self.contours:
            if data.target_image is None:
                self.problem = "the log holds no target image"
                return
            # with an unbounded field of view the features were computed on a canvas padded by
            # ``pad`` on each side, rebuilt here with black borders (exact while the landmarks
            # stay inside the frame)
            self.pad, canvas = canvas_of(spec.intrinsics(),
                                         spec.camera.field_of_view == "bounded", "contours")
            h, w = data.target_image.shape
            inset = (self.pad, self.pad, w + self.pad, h + self.pad)
            look = look_of(spec)  # a realistic scene: tracked, as in the run
            marks = None if look is None else designations(
                look, spec.landmark_objects(), spec.cam2world("target"), canvas)
            self.features = contour_extractor(self._canvas(data.target_image),
                                              len(spec.landmarks), self.width, inset, marks,
                                              spec.appearance, self.gain)
            self.tracked = marks is not None
        elif not data.target_points:
            self.problem = "the log holds no target points to recompute from"

    def _designated(self, data: LogData, features: str, appearance: str) -> None:
        """A log that carries its designations (a rig run, ``uvs track``, textured landmarks):
        measured from the logged target image and label image by the extractor the run used
        (the textures themselves are not needed)."""
        self.pad, self.contours, self.tracked = 0, True, True
        self.appearance = "projective" if appearance == "projective" else "affine"
        if data.target_image is None or data.target_labels is None:
            self.problem = "the log holds no target image or label image"
            return
        self.width = data.target_image.shape[1]
        self.features = designated_extractor(
            data.target_image, masks_of(data.target_labels, "target_labels.png"),
            "texture" if features == "texture" else "contours", self.appearance, self.gain)

    def _canvas(self, image: np.ndarray) -> np.ndarray:
        return np.pad(image, self.pad) if self.pad else image

    def add(self, move: Move) -> None:
        if self.problem or not np.all(np.isfinite(move.omega)) or not move.omega.size:
            return
        if self.features is not None:
            if move.image is None:
                return
            meas = self.features.measure(self._canvas(move.image))
            if not meas:
                self.problem = f"move {move.move}: {meas.reason}"
                return
            again = meas.omega
        else:
            if not move.points:
                return
            again = np.concatenate([appearance_of(t, p, self.width, self.appearance, self.gain)
                                    for t, p in zip(self.data.target_points, move.points,
                                                    strict=True)])
        self.worst = max(self.worst, float(np.abs(again - move.omega).max()))
        self.checked += 1

    def report(self) -> str:
        if self.problem:
            return f"verify: {self.problem}"
        source = "points" if self.features is None else \
            "images, aligned as in the run" if isinstance(self.features, TextureFeatures) \
            else "images, tracked as in the run" if self.tracked else "images"
        return f"verify: {self.checked} moves recomputed from recorded {source}; largest " \
               f"|omega| difference {self.worst:.3g}"


def verify_log(data: LogData) -> str:
    """Verify a log read with its images kept."""
    verifier = Verifier(data)
    for move in data.moves:
        verifier.add(move)
    return verifier.report()
