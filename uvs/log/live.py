"""Live viewing: a Foxglove WebSocket server (the official ``foxglove-sdk``) that serves the
run log's topics, schemas and payloads while the run goes.

The log writer hands every encoded message to :meth:`LiveServer.log` as it adds it to the
file, so the live stream and the file carry the same bytes. With no client connected the SDK
drops a message in about half a microsecond; a connected client that falls behind loses the
oldest messages (the SDK's backlog), never holding the run up.
"""

from __future__ import annotations

from uvs.errors import UvsError


class LiveServer:
    """A WebSocket server on ``host:port`` in its own SDK context (nothing global)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765):
        import foxglove

        self._foxglove = foxglove
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name="uvs", host=host, port=port,
                                                context=self.context)
        except (RuntimeError, OSError, ValueError) as exc:
            text = str(exc).replace("FoxgloveError: ", "")
            raise UvsError(f"--live: cannot serve on {host}:{port}: {text}") from None
        self.host, self.port = host, self.server.port
        self._channels: dict[str, object] = {}

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def advertise(self, topic: str, message_encoding: str, schema_name: str,
                  schema_encoding: str, schema_data: bytes) -> None:
        """A channel like the log's: same topic, encoding and schema."""
        fox = self._foxglove
        self._channels[topic] = fox.Channel(
            topic, message_encoding=message_encoding, context=self.context,
            schema=fox.Schema(name=schema_name, encoding=schema_encoding, data=schema_data))

    def log(self, topic: str, data: bytes, ns: int) -> None:
        channel = self._channels.get(topic)
        if channel is not None:
            channel.log(data, log_time=ns)  # type: ignore[attr-defined]

    def close(self) -> None:
        self.server.stop()
