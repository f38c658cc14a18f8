"""Which setting each timing honours, and the refusal of the rest (``docs/settings.md`` is this
table; ``tests/test_settings.py`` walks it against the spec, the controllers' code and the page).

A key the timing of its spec does not honour is refused, exit 2 naming it, when its value
differs from the default: a spec never sets something that is then silently ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Setting:
    key: str  # a spec key path
    look_then_move: bool  # honoured by the look-then-move controller (uvs.servo.loop)
    continuous: bool  # honoured in continuous timing (uvs.servo.continuous)
    note: str = ""


_T, _F = True, False
SETTINGS: tuple[Setting, ...] = (
    Setting("servo.method", _T, _T, "ibvs (the calibrated baseline) runs look_then_move only"),
    Setting("servo.perturbation.translation", _T, _T),
    Setting("servo.perturbation.rotation", _T, _T),
    Setting("servo.step_limit.translation", _T, _T, "continuous: bounds a frame period's motion "
            "with robot.dynamics"),
    Setting("servo.step_limit.rotation", _T, _T),
    Setting("servo.step_limit.adaptive", _T, _F, "limits that grow and shrink between moves"),
    Setting("servo.step_limit.grow", _T, _F),
    Setting("servo.step_limit.shrink", _T, _F),
    Setting("servo.step_limit.change_high", _T, _F),
    Setting("servo.step_limit.change_low", _T, _F),
    Setting("servo.step_limit.range", _T, _F),
    Setting("servo.tolerance", _T, _T),
    Setting("servo.max_moves", _T, _T, "continuous: a budget of frames"),
    Setting("servo.initial_motion", _T, _F, "perturbation's first move along the optical axis"),
    Setting("servo.fixation", _T, _T),
    Setting("servo.fixation_mode", _T, _F, "continuous fixates by its per-frame law, measured"),
    Setting("servo.fixation_tolerance", _T, _F),
    Setting("servo.lost_grace", _T, _F, "continuous: the first frame without a landmark ends "
            "the run lost"),
    Setting("servo.joint_limits", _T, _F, "continuous moves no joint away from its limits: "
            "an arm under joint control needs joint_limits: off there"),
    Setting("servo.target_motion", _T, _T, "estimate: broyden only"),
    Setting("servo.timing.mode", _T, _T),
    Setting("servo.timing.rate", _F, _T),
    Setting("servo.timing.latency", _F, _T),
    Setting("servo.timing.exposure", _F, _T),
    Setting("servo.latency_compensation", _F, _T),
    Setting("servo.visibility.enabled", _T, _F, "unset: on with a bounded field of view or "
            "features that are measured inside the image only (contours, texture); continuous "
            "keeps no landmark in view"),
    Setting("servo.visibility.margin", _T, _F),
    Setting("servo.weighting", _T, _T),
    Setting("servo.damping", _T, _T, "auto: measured look-then-move, frame in continuous "
            "timing; continuous: the per-frame law measures single frames (measured damps by "
            "one frame's noise, as frame does, but after a mean at rest); settling shrinks its "
            "steps as look-then-move's"),
    Setting("servo.noise_samples", _T, _T),
    Setting("servo.settle_moves", _T, _T, "unset: 16 look-then-move, 8 in continuous timing"),
    Setting("servo.frames", _T, _T),
    Setting("servo.gain", _T, _T),
    Setting("servo.excitation", _T, _F, "broyden's exciting perturbation between moves"),
    Setting("servo.min_perturbation", _T, _T),
    Setting("servo.divergence.cycles", _T, _F, "continuous ends diverged by divergence.factor "
            "only"),
    Setting("servo.divergence.factor", _T, _T),
    Setting("servo.ibvs.focal_length", _T, _F, "method ibvs only"),
    Setting("servo.ibvs.principal_point", _T, _F),
    Setting("servo.ibvs.depth", _T, _F),
    Setting("servo.ibvs.gain", _T, _F),
    Setting("servo.ibvs.adaptive", _T, _F),
    Setting("robot.dynamics.max_velocity", _F, _T, "look-then-move moves are not timed"),
    Setting("robot.dynamics.max_acceleration", _F, _T),
    Setting("features", _T, _F, "contours and texture are measured inside the image only, "
            "which needs the view-keeping step; continuous timing takes points"),
)


def _at(section: Any, path: str) -> Any:
    for part in path.split("."):
        section = getattr(section, part)
    return section


def refusal(spec: Any, defaults: Any) -> tuple[str, str] | None:
    """(key, problem) for the first setting of ``spec`` (a Spec, or anything with ``servo``,
    ``robot`` and ``features``) that its timing does not honour, else None. ``defaults``: the
    same model built with its defaults."""
    timing = spec.servo.timing.mode
    for s in SETTINGS:
        if getattr(s, timing):
            continue
        try:
            value, default = _at(spec, s.key), _at(defaults, s.key)
        except AttributeError:  # a key this spec kind does not have
            continue
        if s.key == "features":
            if value == "points":
                continue
        elif s.key == "servo.joint_limits":
            if value == "off" or spec.robot.model == "free_flyer" \
                    or spec.robot.control != "joint":
                continue
        elif value == default:
            continue
        where = "continuous" if timing == "continuous" else "look_then_move"
        why = f" ({s.note})" if s.note else ""
        return s.key, (f"{value!r} is not honoured in timing.mode: {where}{why}; remove it "
                       f"or change servo.timing.mode")
    return None


def markdown_table() -> str:
    """The table of ``docs/settings.md`` (between its markers)."""
    mark = {True: "honoured", False: "**refused**"}
    rows = ["| key | look_then_move | continuous | note |", "|---|---|---|---|"]
    rows += [f"| `{s.key}` | {mark[s.look_then_move]} | {mark[s.continuous]} | {s.note} |"
             for s in SETTINGS]
    return "\n".join(rows)


if __name__ == "__main__":  # python -m uvs.spec.settings: the page's table
    print(markdown_table())
