"""Frames averaged at rest: one measurement whose noise falls by the square root of the
number of frames."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from uvs.records import Measurement


def mean_of_frames(measure: Callable[[], Measurement], frames: int,
                   counted: Callable[[], None]) -> Measurement:
    """One measurement, or the mean of ``frames`` taken at rest (noise / sqrt(frames));
    ``counted()`` is called once for every camera frame taken.

    A frame in which a landmark could not be measured is left out of the mean; when fewer
    than half of the frames were measured, the measurement fails with the last reason.
    """
    first = measure()
    counted()
    if frames <= 1 or not first:
        return first
    samples, failed = [first], first
    for _ in range(frames - 1):
        again = measure()
        counted()
        if again and again.omega.shape == first.omega.shape:
            samples.append(again)
        elif not again:
            failed = again
    if 2 * len(samples) < frames:
        return dataclasses.replace(failed, reason=f"{failed.reason} ({frames - len(samples)} "
                                   f"of {frames} frames at rest)")
    return dataclasses.replace(
        first, omega=np.mean([m.omega for m in samples], axis=0),
        fixation_point=np.mean([m.fixation_point for m in samples], axis=0))
