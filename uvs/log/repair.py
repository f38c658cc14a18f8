"""Repair: a complete, indexed copy of whatever a truncated or corrupt log still holds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uvs.log.mcap_file import McapFile
from uvs.log.scan import Scan, scan


def repair(src: str | Path, dst: str | Path) -> int:
    """Write a complete, indexed copy of every intact message, attachment and metadata record
    of ``src`` to ``dst`` in one streaming pass; returns the message count."""
    found = Scan()
    with open(dst, "wb") as fh:
        writer = McapFile(fh)
        writer.start(profile="", library="uvs repair")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}

        def copy(channel: Any, message: Any) -> None:
            sid = channel.schema_id
            if sid and sid not in schemas and sid in found.schemas:
                s = found.schemas[sid]
                schemas[sid] = writer.register_schema(s.name, s.encoding, s.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas.get(sid, 0),
                    dict(channel.metadata))
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, sequence=message.sequence)

        scan(src, copy, into=found)
        for a in found.attachments.values():
            writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for name, meta in found.metadata.items():
            writer.add_metadata(name, meta)
        writer.finish()
    return found.messages
