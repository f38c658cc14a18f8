"""Frames averaged at rest: one measurement whose noise falls by the square root of the
number of frames."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from uvs.records import Measurement


def mean_of_frames(measure: Callable[[], Measurement], frames: int,
                   counted: Callable[[], None]) -> Measurement:
    """One measurement, or the mean of ``frames`` taken at rest (:func:`mean_at_rest`);
    ``counted()`` is called once for every camera frame taken. A first frame that failed is
    the answer: no more are taken."""
    first = measure()
    counted()
    if frames <= 1 or not first:
        return first
    taken = [first]
    for _ in range(frames - 1):
        taken.append(measure())
        counted()
    return mean_at_rest(taken)


def mean_at_rest(taken: Sequence[Measurement]) -> Measurement:
    """The mean of frames taken at rest, the first's other fields kept (noise / sqrt(frames)).

    A frame in which a landmark could not be measured is left out of the mean; when fewer
    than half of the frames were measured, the measurement fails with the last reason.
    """
    first = taken[0]
    if len(taken) <= 1 or not first:
        return first
    samples, failed = [first], first
    for again in taken[1:]:
        if again and again.omega.shape == first.omega.shape:
            samples.append(again)
        elif not again:
            failed = again
    frames = len(taken)
    if 2 * len(samples) < frames:
        return dataclasses.replace(failed, reason=f"{failed.reason} ({frames - len(samples)} "
                                   f"of {frames} frames at rest)")
    return dataclasses.replace(
        first, omega=np.mean([m.omega for m in samples], axis=0),
        fixation_point=np.mean([m.fixation_point for m in samples], axis=0))
