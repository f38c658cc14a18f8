"""MCAP run logs that open in Foxglove: the only module that imports mcap.

Topics (one message per move; sequence = move number; log_time = publish_time = simulated time,
``SIM_STEP_NS`` per move): ``/camera/image`` (foxglove.RawImage, protobuf), ``/camera/pose`` and
``/camera/target_pose`` (foxglove.PoseInFrame), ``/tf`` (foxglove.FrameTransform world ->
camera), ``/servo/omega``, ``/servo/jacobian``, ``/servo/command`` (uvs.* JSON), ``/landmarks``
(foxglove.SceneUpdate, once), ``/camera/target_image`` and ``/camera/target_points`` (once),
``/log`` (foxglove.Log).
Metadata ``uvs.run`` and ``uvs.result``; the spec verbatim as attachment ``spec.yaml``.

The package's rooms: ``schemas`` (topics, JSON schemas, payload encoders), ``writer`` (run and
field logs, background flush), ``scan`` (one streaming pass that survives truncated and corrupt
files), ``reader`` (logs back into records) and ``repair``.
"""

from uvs.log.reader import FieldData, LogData, NotUvsLog, log_kind, read_field, read_log
from uvs.log.repair import repair
from uvs.log.scan import NotMcap
from uvs.log.schemas import raw_image
from uvs.log.writer import FieldLog, RunLog, utc_stamp

__all__ = ["FieldData", "FieldLog", "LogData", "NotMcap", "NotUvsLog", "RunLog", "log_kind",
           "raw_image", "read_field", "read_log", "repair", "utc_stamp"]
