"""The servo: blind controllers that see measurements and send actuator commands.

Rooms, from the bottom up: ``config`` (settings), ``limits`` (step limits), ``noise`` (noise
floor, damped step), ``loop`` (moves, records, stopping rules), ``sweep`` (deliberate moves),
``fixation``, ``settle`` (averaging at the noise floor), ``methods`` (one file per method) and
``controller`` (the paper's loop end to end). Each imports only rooms below it.
"""

from uvs.servo.config import ServoConfig
from uvs.servo.controller import Controller

__all__ = ["Controller", "ServoConfig"]
