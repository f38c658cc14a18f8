"""Servo settings as plain frozen values (uvs.spec builds them; the servo imports no YAML)."""

from __future__ import annotations

from dataclasses import dataclass

METHODS = ("calibration", "perturbation", "broyden")  # the blind methods (uvs.servo.registry)
BASELINE = "ibvs"  # the calibrated baseline (uvs.baselines), a method name in a spec


@dataclass(frozen=True)
class ServoConfig:
    method: str = "calibration"
    perturbation_translation: float = 0.1
    perturbation_rotation: float = 0.5
    step_translation: float = 1.0
    step_rotation: float = 5.0
    adaptive: bool = False
    grow: float = 1.5
    shrink: float = 0.5
    change_high: float = 0.1  # omega change of a full-limit move above which the limit shrinks
    change_low: float = 0.02  # ... below which it grows
    limit_range: float = 10.0  # adaptive limits stay within [1/range, range] x the spec's limit
    tolerance: float = 1e-3
    max_moves: int = 1000
    initial_motion: str = "optical_axis"  # optical_axis | none
    fixation: bool = False
    fixation_mode: str = "measured"  # measured | computed (calibrated: needs focal length)
    fixation_tolerance: float = 0.003  # fixation error (fraction of image width) to correct
    fixation_iterations: int = 3
    gain: float | None = None  # broyden step gain; None: 0.8 noise-free, 1.0 with noise
    excitation: float = 0.3  # broyden: exciting perturbation, fraction of the perturbation size
    min_perturbation: float = 0.0  # perturbation sizes shrink with error down to this fraction
    condition_max: float = 1e4  # broyden: recalibrate when cond(L) exceeds this
    divergence_cycles: int = 30  # cycles without a new best error before stopping as diverged
    divergence_factor: float = 20.0  # |omega| above this times the initial: diverged at once
    lost_grace: int = 0  # moves a landmark may stay unmeasurable before the run ends lost
    weighting: str = "none"  # noise | none: each row of omega weighted by its measured noise
    damping: str = "frame"  # frame | measured: the noise that damps a step (uvs.servo.noise)
    noise_samples: int = 3  # measurements at rest at the start to estimate the noise floor
    settle_moves: int = 8  # averaging moves once |omega| is at the noise floor
    frames: int = 64  # with measured noise: most frames averaged at rest per precise measurement
    joint_limits: str = "avoid"  # avoid | off: a redundant arm's null-space limit avoidance
    target_motion: str = "ignore"  # estimate | ignore: broyden's estimate of the target's motion
    # when the servo sees and moves (uvs.servo.continuous): look_then_move | continuous, frames
    # a second, frames of latency, exposure (s), prediction of the present omega (on | off)
    timing: str = "look_then_move"
    rate: float = 30.0
    latency: int = 0
    exposure: float = 0.0
    latency_compensation: bool = True
    # the robot's limits per actuator (units or degrees a second, and a second squared), which
    # its controller is configured with; None: unlimited
    max_velocity: tuple[float, ...] | None = None
    max_acceleration: tuple[float, ...] | None = None
    visibility: bool = False  # keep every landmark inside the image (uvs.servo.visibility)
    visibility_margin: float = 10.0  # px from the image's border

    def __post_init__(self) -> None:
        """A word setting outside its choices is refused naming it (a bare KeyError later)."""
        from uvs.errors import UvsError

        for name, allowed in CHOICES.items():
            value = getattr(self, name)
            if value not in allowed:
                raise UvsError(f"ServoConfig.{name}: {value!r} is not one of "
                               f"{', '.join(allowed)}")


CHOICES = {"method": METHODS + (BASELINE,), "initial_motion": ("optical_axis", "none"),
           "fixation_mode": ("measured", "computed"), "weighting": ("noise", "none"),
           "damping": ("frame", "measured"), "joint_limits": ("avoid", "off"),
           "target_motion": ("estimate", "ignore"),
           "timing": ("look_then_move", "continuous")}
