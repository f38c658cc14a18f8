"""One streaming pass over an MCAP file that survives what a file can suffer: cut short by a
killed run (truncated), damaged in the middle (corrupt: a chunk that does not decompress, a
record whose length runs past the end), or not written by uvs at all.

Messages are handed to a callback as they are read, so memory stays bounded by one chunk
whatever the file's length. Nothing here interprets the messages: that is the reader's job.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from uvs.errors import UvsError

MAGIC = b"\x89MCAP0\r\n"


class NotMcap(UvsError):
    """The file is not an MCAP file."""


@dataclass
class Scan:
    """What one pass found besides the messages."""

    library: str = ""
    header: bool = False  # the MCAP header record was read
    finished: bool = False  # the file ends with the MCAP magic: its writer finished it
    footer: bool = False  # the pass reached the footer
    problems: list[str] = field(default_factory=list)  # damage met on the way
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, Attachment] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    messages: int = 0
    chunks: int = 0
    bad_chunks: int = 0

    @property
    def state(self) -> str:
        """``complete``, ``truncated`` (cut short, nothing else wrong seen) or ``corrupt``."""
        if self.finished:
            return "complete" if self.footer and not self.problems else "corrupt"
        return "truncated" if all(p.startswith("ends") for p in self.problems) else "corrupt"


OnMessage = Callable[[Channel, Message], None]


def scan(path: str | Path, on_message: OnMessage | None = None,
         stop_at_first_chunk: bool = False, into: Scan | None = None) -> Scan:
    """Read ``path`` record by record; ``on_message(channel, message)`` for every message of
    every intact chunk. ``stop_at_first_chunk`` reads only the header, metadata and
    attachments that a uvs log writes before its first chunk. ``into`` is filled as the pass
    goes (a callback can read its schemas)."""
    path = Path(path)
    size = os.path.getsize(path)
    out = Scan() if into is None else into
    with open(path, "rb") as fh:
        if fh.read(len(MAGIC)) != MAGIC:
            raise NotMcap(f"{path}: not an MCAP file")
        if size >= 2 * len(MAGIC):
            fh.seek(size - len(MAGIC))
            out.finished = fh.read(len(MAGIC)) == MAGIC
        channels: dict[int, Channel] = _summary_channels(fh, out) if out.finished else {}
        fh.seek(0)
        reader = StreamReader(fh, emit_chunks=True, record_size_limit=size)
        records = iter(reader.records)
        while True:
            at = fh.tell()
            try:
                rec = next(records, None)
            except Exception as exc:  # noqa: BLE001 - any damage ends the pass, said so
                out.problems.append(_damage(exc, at, fh.tell() >= size))
                break
            if rec is None:
                break
            if isinstance(rec, Header):
                out.header, out.library = True, rec.library
            elif isinstance(rec, Metadata):
                out.metadata.setdefault(rec.name, dict(rec.metadata))
            elif isinstance(rec, Attachment):
                out.attachments.setdefault(rec.name, rec)
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Schema):
                out.schemas.setdefault(rec.id, rec)
            elif isinstance(rec, Footer):
                out.footer = True
            elif isinstance(rec, Chunk):
                if stop_at_first_chunk:
                    break
                out.chunks += 1
                _chunk(rec, channels, out, on_message, at)
            elif isinstance(rec, Message):  # an unchunked message
                _deliver(rec, channels, out, on_message)
    return out


def _summary_channels(fh, out: Scan) -> dict[int, Channel]:
    """A finished file repeats its channels and schemas in the summary at its end: read first,
    they let messages after a damaged chunk (where a channel was first defined) be read."""
    from mcap.reader import SeekingReader

    try:
        fh.seek(0)
        summary = SeekingReader(fh).get_summary()
    except Exception:  # noqa: BLE001 - a damaged summary: the chunks still define channels
        return {}
    if summary is None:
        return {}
    out.schemas.update(summary.schemas)
    return dict(summary.channels)


def _damage(exc: Exception, at: int, at_end: bool) -> str:
    from mcap.exceptions import EndOfFile, RecordLengthLimitExceeded

    if isinstance(exc, EndOfFile) or at_end:
        return f"ends in the middle of a record at byte {at}"
    if isinstance(exc, RecordLengthLimitExceeded):
        return f"a record at byte {at} claims more bytes than the file has"
    return f"unreadable record at byte {at} ({type(exc).__name__})"


def _chunk(rec: Chunk, channels: dict[int, Channel], out: Scan,
           on_message: OnMessage | None, at: int) -> None:
    if rec.uncompressed_size > 4 << 30:
        out.bad_chunks += 1
        out.problems.append(f"the chunk at byte {at} claims {rec.uncompressed_size} bytes")
        return
    try:
        inner = breakup_chunk(rec)
    except Exception as exc:  # noqa: BLE001 - a damaged chunk is skipped, said so
        out.bad_chunks += 1
        out.problems.append(f"the chunk at byte {at} does not decompress "
                            f"({type(exc).__name__}); its messages are lost")
        return
    for item in inner:
        if isinstance(item, Channel):
            channels[item.id] = item
        elif isinstance(item, Schema):
            out.schemas.setdefault(item.id, item)
        elif isinstance(item, Message):
            _deliver(item, channels, out, on_message)


def _deliver(msg: Message, channels: dict[int, Channel], out: Scan,
             on_message: OnMessage | None) -> None:
    channel = channels.get(msg.channel_id)
    if channel is None:
        out.problems.append(f"a message on unknown channel {msg.channel_id}")
        return
    out.messages += 1
    if on_message is not None:
        on_message(channel, msg)
