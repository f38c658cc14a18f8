"""Servo settings as plain frozen values (uvs.spec builds them; the servo imports no YAML).

:class:`ServoConfig` is nested as a spec's ``servo:`` block is: the method's own settings at the
top, and five sections, each handed only to what reads it: :class:`StepSettings` (perturbation
sizes and step limits, to :class:`uvs.servo.limits.StepLimits`), :class:`NoiseSettings`,
:class:`StopSettings` (to the stopping rules), :class:`ViewSettings` (keeping the landmarks in
view) and :class:`TimingSettings` (when the servo sees and moves). :meth:`ServoConfig.of` builds
one from flat keywords (``ServoConfig.of(method="broyden", tolerance=1e-6)``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

METHODS = ("calibration", "perturbation", "broyden")  # the blind methods (uvs.servo.registry)
BASELINE = "ibvs"  # the calibrated baseline (uvs.baselines), a method name in a spec


@dataclass(frozen=True)
class StepSettings:
    """Deliberate moves' sizes and the step limits (``servo.perturbation``,
    ``servo.step_limit``, ``servo.min_perturbation``), in spec length units and degrees."""

    perturbation_translation: float = 0.1
    perturbation_rotation: float = 0.5
    limit_translation: float = 1.0
    limit_rotation: float = 5.0
    adaptive: bool = False
    grow: float = 1.5
    shrink: float = 0.5
    change_high: float = 0.1  # omega change of a full-limit move above which the limit shrinks
    change_low: float = 0.02  # ... below which it grows
    limit_range: float = 10.0  # adaptive limits stay within [1/range, range] x the spec's limit
    min_perturbation: float = 0.0  # perturbation sizes shrink with error down to this fraction


@dataclass(frozen=True)
class NoiseSettings:
    """Measurement noise: weighting, damping, the floor at the start, settling, averaging."""

    weighting: str = "none"  # noise | none: each row of omega weighted by its measured noise
    # auto | measured | frame: the noise that damps a step (uvs.servo.noise); auto is measured
    # look-then-move and frame in continuous timing (ServoCore.damping_mode), as a spec's is
    damping: str = "auto"
    samples: int = 3  # measurements at rest at the start to estimate the noise floor
    # averaging moves once |omega| is at the noise floor; None: the timing's own
    # (ServoCore.settle_moves: 16 look-then-move, 8 in continuous timing)
    settle_moves: int | None = None
    frames: int = 64  # with measured noise: most frames averaged at rest per precise measurement


@dataclass(frozen=True)
class StopSettings:
    """The rules that end a run (``servo.tolerance``, ``max_moves``, ``divergence``,
    ``lost_grace``)."""

    tolerance: float = 1e-3
    max_moves: int = 1000
    divergence_cycles: int = 30  # cycles without a new best error before stopping as diverged
    divergence_factor: float = 20.0  # |omega| above this times the initial: diverged at once
    lost_grace: int = 0  # moves a landmark may stay unmeasurable before the run ends lost


@dataclass(frozen=True)
class ViewSettings:
    """Keeping every landmark inside the image (uvs.servo.visibility)."""

    enabled: bool = False
    margin: float = 10.0  # px from the image's border


@dataclass(frozen=True)
class TimingSettings:
    """When the servo sees and moves (uvs.servo.continuous): look_then_move | continuous,
    frames a second, frames of latency, exposure (s), prediction of the present omega; the
    robot's limits per actuator (units or degrees a second, and a second squared) its
    controller is configured with (None: unlimited)."""

    mode: str = "look_then_move"
    rate: float = 30.0
    latency: int = 0
    exposure: float = 0.0
    latency_compensation: bool = True
    max_velocity: tuple[float, ...] | None = None
    max_acceleration: tuple[float, ...] | None = None


SECTIONS = {"steps": StepSettings, "noise": NoiseSettings, "stopping": StopSettings,
            "view": ViewSettings, "timing": TimingSettings}
# flat keywords of ServoConfig.of whose name in their section differs
ALIASES = {"step_translation": ("steps", "limit_translation"),
           "step_rotation": ("steps", "limit_rotation"),
           "noise_samples": ("noise", "samples"), "visibility": ("view", "enabled"),
           "visibility_margin": ("view", "margin"), "timing": ("timing", "mode")}


@dataclass(frozen=True)
class ServoConfig:
    method: str = "calibration"
    initial_motion: str = "optical_axis"  # optical_axis | none
    fixation: bool = False
    fixation_mode: str = "measured"  # measured | computed (calibrated: needs focal length)
    fixation_tolerance: float = 0.003  # fixation error (fraction of image width) to correct
    fixation_iterations: int = 3
    gain: float | None = None  # broyden step gain; None: 0.8 noise-free, 1.0 with noise
    excitation: float = 0.3  # broyden: exciting perturbation, fraction of the perturbation size
    condition_max: float = 1e4  # broyden: recalibrate when cond(L) exceeds this
    joint_limits: str = "avoid"  # avoid | off: a redundant arm's null-space limit avoidance
    target_motion: str = "ignore"  # estimate | ignore: broyden's estimate of the target's motion
    steps: StepSettings = field(default_factory=StepSettings)
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    stopping: StopSettings = field(default_factory=StopSettings)
    view: ViewSettings = field(default_factory=ViewSettings)
    timing: TimingSettings = field(default_factory=TimingSettings)

    def __post_init__(self) -> None:
        """A word setting outside its choices is refused naming it (a bare KeyError later)."""
        from uvs.errors import UvsError

        for name, allowed in CHOICES.items():
            value: Any = self
            for part in name.split("."):
                value = getattr(value, part)
            if value not in allowed:
                raise UvsError(f"ServoConfig.{name}: {value!r} is not one of "
                               f"{', '.join(allowed)}")

    @classmethod
    def of(cls, **settings: Any) -> ServoConfig:
        """A config from flat keywords: the top's own fields, every section's by its name
        (``tolerance``, ``frames``, ...) or by its flat alias (``step_translation``,
        ``noise_samples``, ``visibility``, ``visibility_margin``, ``timing`` for the mode)."""
        from uvs.errors import UvsError

        top: dict[str, Any] = {}
        parts: dict[str, dict[str, Any]] = {name: {} for name in SECTIONS}
        owner = {f.name: section for section, kind in SECTIONS.items()
                 for f in dataclasses.fields(kind)}
        own = {f.name for f in dataclasses.fields(cls)} - set(SECTIONS)
        for key, value in settings.items():
            if key in ALIASES:
                section, name = ALIASES[key]
                parts[section][name] = value
            elif key in own:
                top[key] = value
            elif key in owner:
                parts[owner[key]][key] = value
            else:
                raise UvsError(f"ServoConfig.of: no setting {key!r}")
        return cls(**top, **{name: SECTIONS[name](**values) for name, values in parts.items()})


CHOICES = {"method": METHODS + (BASELINE,), "initial_motion": ("optical_axis", "none"),
           "fixation_mode": ("measured", "computed"), "noise.weighting": ("noise", "none"),
           "noise.damping": ("auto", "frame", "measured"), "joint_limits": ("avoid", "off"),
           "target_motion": ("estimate", "ignore"),
           "timing.mode": ("look_then_move", "continuous")}
