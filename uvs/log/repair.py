"""Repair: a complete, indexed copy of whatever a (truncated) log holds."""

from __future__ import annotations

from pathlib import Path

from mcap.writer import CompressionType, Writer

from uvs.log.reader import raw_records


def repair(src: str | Path, dst: str | Path) -> int:
    """Write a complete, indexed copy of whatever ``src`` holds; returns the message count."""
    msgs, _trunc, atts, meta = raw_records(Path(src))
    with open(dst, "wb") as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD)
        writer.start(profile="", library="uvs repair")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in msgs:
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(channel.schema_id, 0), dict(channel.metadata))
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, sequence=message.sequence)
        for a in atts:
            writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for m in meta:
            writer.add_metadata(m.name, dict(m.metadata))
        writer.finish()
    return len(msgs)
