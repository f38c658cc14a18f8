"""The servo algorithms: blind controllers that see measurements and send actuator commands."""

from uvs.servo.config import ServoConfig
from uvs.servo.controller import Controller

__all__ = ["Controller", "ServoConfig"]
