"""Where each number of omega sits: one description of the feature vector.

omega is a stack of per-landmark blocks of named appearance parameters (the paper's six affine
invariants ``div, curl, def1, def2, tx, ty``, or with projective appearance those and ``px,
py``). Everything that reads omega by position (the
servo's fixation and servoed rows, the log's labels, replay and the movement field) asks a
:class:`FeatureLayout` instead of doing arithmetic on the block size.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

AFFINE = ("div", "curl", "def1", "def2", "tx", "ty")
PROJECTIVE = AFFINE + ("px", "py")  # and the homography's perspective row (uvs.projective)
APPEARANCES = {"affine": AFFINE, "projective": PROJECTIVE}
FIXATION = ("tx", "ty")  # the landmark centroid's image displacement, over the image width
# projective appearance: px, py = gain x spread x the homography's perspective row; the default
# of the spec's ``perspective_gain`` (why 2.5: uvs.vision.projective)
PERSPECTIVE_GAIN = 2.5


@dataclass(frozen=True)
class FeatureLayout:
    """``landmarks`` blocks of the parameters ``names``, landmark-major; ``gain``: the
    perspective gain that scales px, py (projective appearance)."""

    landmarks: int
    names: tuple[str, ...] = AFFINE
    gain: float = PERSPECTIVE_GAIN

    @classmethod
    def of(cls, appearance: str, landmarks: int,
           gain: float = PERSPECTIVE_GAIN) -> FeatureLayout:
        """The layout of ``landmarks`` landmarks under ``appearance`` (affine | projective)."""
        return cls(landmarks, APPEARANCES[appearance], gain)

    @classmethod
    def affine_for(cls, size: int) -> FeatureLayout:
        """The affine layout of an omega of ``size`` entries (a whole number of blocks)."""
        if size % len(AFFINE):
            raise ValueError(f"omega of {size} entries is not a whole number of affine blocks")
        return cls(size // len(AFFINE))

    @property
    def appearance(self) -> str:
        return next(k for k, v in APPEARANCES.items() if v == self.names)

    @property
    def block(self) -> int:
        """Entries per landmark."""
        return len(self.names)

    @property
    def size(self) -> int:
        return self.landmarks * self.block

    def labels(self) -> list[str]:
        """``L0.div`` ... ``L{n-1}.ty``: the name of every entry."""
        return [f"L{i}.{name}" for i in range(self.landmarks) for name in self.names]

    def rows(self, name: str) -> np.ndarray:
        """Indices of parameter ``name`` in every landmark's block."""
        return np.arange(self.landmarks) * self.block + self.names.index(name)

    @cached_property
    def fixation_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices of tx and of ty: the rows that describe the fixation point."""
        return self.rows(FIXATION[0]), self.rows(FIXATION[1])

    def servoed_rows(self, fixation: bool) -> np.ndarray:
        """The rows the servo nulls through its Jacobian: all, or all but tx, ty when
        fixation holds the landmarks' centroid in place."""
        if not fixation:
            return np.arange(self.size)
        fixed = np.concatenate(self.fixation_rows)
        return np.array([i for i in range(self.size) if i not in fixed])

    def fixation_error(self, omega: np.ndarray) -> np.ndarray:
        """(2,) mean landmark centroid displacement over the image width."""
        tx, ty = self.fixation_rows
        return np.array([omega[tx].mean(), omega[ty].mean()])

    def fixation_motion(self, jacobian: np.ndarray, step: np.ndarray) -> np.ndarray:
        """(2,) fixation error change that ``step`` is predicted to cause."""
        tx, ty = self.fixation_rows
        return np.array([jacobian[tx].mean(axis=0) @ step, jacobian[ty].mean(axis=0) @ step])

    def mean(self, omega: np.ndarray, name: str) -> float:
        """Mean of parameter ``name`` over the landmarks."""
        return float(np.mean(omega[self.rows(name)]))

    def missing(self, columns: int | None = None) -> np.ndarray:
        """An omega (or, with ``columns``, a Jacobian) of NaN: nothing was measured."""
        shape = (self.size,) if columns is None else (self.size, columns)
        return np.full(shape, np.nan)
