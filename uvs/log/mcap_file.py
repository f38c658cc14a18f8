"""An MCAP file written chunk by chunk, its chunks compressed and written by a background thread.

The records are the MCAP specification's (https://mcap.dev/spec): a header, schemas, channels
and messages in zstd chunks each followed by its message indexes, attachments and metadata
between the chunks, and a summary (schemas, channels, statistics, chunk, attachment and
metadata indexes, summary offsets) before the footer. On the caller's thread a message costs
one ``struct.pack_into`` of its record header and one copy of its payload (given whole or in
parts: an image's pixels are copied straight from the array) into the chunk's buffer; the
chunk is compressed in one zstd call on the process's one writer thread, which releases the GIL for
all of it. The ``mcap`` package's writer, which uvs used before, builds a record object per
message and copies every payload into a ``BytesIO``; the files it writes and these are read by
the same readers (tests/test_mcap_file.py, tests/test_log.py: the ``mcap`` readers, the stream
scan of a damaged file, the TypeScript ``@mcap/core`` reader).

Chunk CRCs are not computed (a zero CRC reads as "not computed"): crc32 of a 300 kB image
cost 115 us, the largest single cost of logging a move. At most one chunk is in flight: the
next one waits for it, so a run's memory holds two chunks at most. A chunk that fails to be
written is written again, from the same offset, by the next flush or by :meth:`finish`; its
error is raised to the caller of that flush.
"""

from __future__ import annotations

import os
import struct
import threading
from array import array
from concurrent.futures import Future, ThreadPoolExecutor
from typing import BinaryIO

import numpy as np
import zstandard

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
CHUNK, MESSAGE_INDEX, CHUNK_INDEX, ATTACHMENT, ATTACHMENT_INDEX = 0x06, 0x07, 0x08, 0x09, 0x0A
STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = 0x0B, 0x0C, 0x0D, 0x0E, 0x0F
MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish time
MESSAGE_FIELDS = 2 + 4 + 8 + 8
ZSTD_LEVEL = 3  # zstd's default, the ``mcap`` writer's
# Chunk buffers once their chunk is written, for the next chunk of this file or of the next
# file of the process: a buffer's pages are faulted in the first time they are written (about
# 40 us a 300 kB image), once per buffer. At most KEPT_BUFFERS wait here (a file uses two: the
# chunk being filled and the one in flight).
_FREE: list[np.ndarray] = []
_FREE_LOCK = threading.Lock()  # files written on several threads at once take turns at it
KEPT_BUFFERS = 2
# One writer thread for every file of the process, started with the first (a thread of its
# own per file cost 0.1-0.3 ms a file to start and join, a fifth of a 14-move run's log), and
# a zstd compressor per thread that compresses: a new one allocates its tables on its first
# chunk, 1.5 ms for four 300 kB images against 0.55 ms for one used before. Keyed by process,
# so that a forked child starts its own thread (the parent's does not exist in it).
_WRITER: tuple[int, ThreadPoolExecutor] | None = None
_WRITER_LOCK = threading.Lock()
_COMPRESSORS = threading.local()


def _writer_thread() -> ThreadPoolExecutor:
    global _WRITER
    with _WRITER_LOCK:
        if _WRITER is None or _WRITER[0] != os.getpid():
            _WRITER = (os.getpid(), ThreadPoolExecutor(1, thread_name_prefix="uvs-log-flush"))
        return _WRITER[1]


def _compress(data) -> bytes:
    """``data`` compressed by this thread's zstd compressor (its output is a fresh one's)."""
    compressor = getattr(_COMPRESSORS, "zstd", None)
    if compressor is None:
        compressor = _COMPRESSORS.zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
    return compressor.compress(data)


def _take_buffer(capacity: int) -> np.ndarray:
    """A free buffer of at least ``capacity`` bytes (smaller ones are dropped), else a new one
    (``np.empty``: its pages untouched until written)."""
    with _FREE_LOCK:
        while _FREE:
            buf = _FREE.pop()
            if len(buf) >= capacity:
                return buf
    return np.empty(capacity, np.uint8)


def _give_back(buf: np.ndarray) -> None:
    with _FREE_LOCK:
        _FREE.append(buf)
        del _FREE[:-KEPT_BUFFERS]


def _text(s: str) -> bytes:
    b = s.encode("utf-8")
    return struct.pack("<I", len(b)) + b


def _map(items: dict[str, str]) -> bytes:
    body = b"".join(_text(k) + _text(v) for k, v in items.items())
    return struct.pack("<I", len(body)) + body


def record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


class _Chunk:
    """The records of one chunk, in order, in a buffer that is reused chunk after chunk (a
    fresh 3 MB buffer a chunk costs more in page faults than copying the images into it),
    and each channel's (log time, offset) pairs."""

    def __init__(self, buf: np.ndarray) -> None:
        self.buf = buf  # uint8, from np.empty: its pages are not touched until written (a
        # bytearray(n) is zero-filled: 5 ms for a chunk's 9 MB)
        self.view = buf.data  # a memoryview's slice assignment is a memcpy; a
        # bytearray's took 150 us for a 300 kB image
        self.size = 0
        self.start = self.end = 0
        self.index: dict[int, array] = {}

    def add(self, data) -> None:
        """``data`` (any contiguous bytes) copied in after the records so far."""
        end = self.size + len(data)
        if end > len(self.buf):
            self.grow(end)
        self.view[self.size:end] = data
        self.size = end

    def grow(self, size: int) -> None:
        """Room for ``size`` bytes at least."""
        buf = np.empty(max(size, 2 * len(self.buf)), np.uint8)
        buf[:self.size] = self.buf[:self.size]
        self.view.release()
        self.buf, self.view = buf, buf.data

    def seal(self) -> None:
        """The first and last message time, once no more messages come."""
        times = [index[0::2] for index in self.index.values()]
        self.start = min(min(t) for t in times)
        self.end = max(max(t) for t in times)


class McapFile:
    """The calls of ``mcap.writer.Writer`` a uvs log makes: ``start``, ``register_schema``,
    ``register_channel``, ``add_message``, ``add_attachment``, ``add_metadata``, ``flush``
    (the chunk so far goes to the background thread) and ``finish``. A chunk is also cut when
    it grows past ``chunk_size`` bytes. The stream is not closed."""

    def __init__(self, stream: BinaryIO, chunk_size: int = 1024 * 1024):
        self._stream, self.chunk_size = stream, chunk_size
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._capacity = chunk_size + (1 << 20)
        self._chunk = self._new_chunk()
        self._counts: dict[int, int] = {}
        self._start: int | None = None
        self._end = 0
        self._chunk_indexes: list[bytes] = []
        self._attachment_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._attachments = self._metadata = 0
        self._thread = _writer_thread()
        self._in_flight: Future | None = None
        # chunks and (record, index opcode, index tail) to be written, in order; the writer
        # thread pops each once it is in the file
        self._queue: list[_Chunk | tuple[bytes, int, bytes]] = []
        self._offset = 0  # where the next record goes in the file (the writer thread's)

    # -- the caller's side ---------------------------------------------------------------

    def start(self, profile: str = "", library: str = "") -> None:
        self._write(MAGIC + record(HEADER, _text(profile) + _text(library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        rec = record(SCHEMA, struct.pack("<H", sid) + _text(name) + _text(encoding)
                     + struct.pack("<I", len(data)) + data)
        self._schemas.append(rec)
        self._chunk.add(rec)  # in the chunk, so a stream reader meets it before its messages
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        cid = len(self._channels)
        rec = record(CHANNEL, struct.pack("<HH", cid, schema_id) + _text(topic)
                     + _text(message_encoding) + _map(metadata or {}))
        self._channels.append(rec)
        self._chunk.add(rec)
        return cid

    def add_message(self, channel_id: int, log_time: int, data: bytes | tuple,
                    publish_time: int, sequence: int = 0) -> None:
        """``data`` is the payload, or a tuple of contiguous buffers (bytes, memoryviews of
        byte arrays) that together are the payload: each is copied into the chunk once."""
        chunk = self._chunk
        start = at = chunk.size
        parts = data if type(data) is tuple else (data,)
        length = 0
        for part in parts:
            length += len(part)
        end = at + MESSAGE_HEAD.size + length
        if end > len(chunk.buf):
            chunk.grow(end)
        view = chunk.view
        MESSAGE_HEAD.pack_into(view, at, MESSAGE, MESSAGE_FIELDS + length, channel_id,
                               sequence, log_time, publish_time)
        at += MESSAGE_HEAD.size
        for part in parts:
            view[at:at + len(part)] = part
            at += len(part)
        index = chunk.index.get(channel_id)  # indexed once it is whole
        if index is None:
            index = chunk.index[channel_id] = array("Q")
        index.append(log_time)
        index.append(start)
        chunk.size = end
        if end > self.chunk_size:
            self.flush()

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str,
                       data: bytes) -> None:
        head = struct.pack("<QQ", log_time, create_time) + _text(name) + _text(media_type)
        rec = record(ATTACHMENT, head + struct.pack("<Q", len(data)) + data
                     + struct.pack("<I", 0))
        tail = struct.pack("<QQQ", log_time, create_time, len(data)) + _text(name) \
            + _text(media_type)
        self._attachments += 1
        self._send((rec, ATTACHMENT_INDEX, tail))

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._metadata += 1
        self._send((record(METADATA, _text(name) + _map(data)), METADATA_INDEX, _text(name)))

    def flush(self) -> None:
        """The chunk so far to the writer thread, after the one in flight is written (its
        error, if any, is raised here; that chunk is written again by the next flush). A
        chunk without messages waits for the next."""
        self._send(self._take_chunk())

    def finish(self) -> None:
        """The last chunk, the data end, the summary and the footer. An error of the write in
        flight is raised after the file is finished, if what failed could be written again."""
        try:
            chunk = self._take_chunk()
            if chunk is not None:
                self._queue.append(chunk)
            failed: BaseException | None = None
            try:
                self._wait()
            except Exception as exc:  # noqa: BLE001 - raised below, once the file is whole
                failed = exc
            self._write_queue()
            self._write_summary()
            if failed is not None:
                raise failed
        finally:
            self._chunk.view.release()
            _give_back(self._chunk.buf)

    def _take_chunk(self) -> _Chunk | None:
        """The chunk so far, sealed, with a new one in its place; None if it has no messages
        (its schemas and channels stay for the next)."""
        chunk = self._chunk
        if not chunk.index:
            return None
        chunk.seal()
        for cid, index in chunk.index.items():
            self._counts[cid] = self._counts.get(cid, 0) + len(index) // 2
        self._start = chunk.start if self._start is None else min(self._start, chunk.start)
        self._end = max(self._end, chunk.end)
        self._chunk = self._new_chunk()
        return chunk

    def _new_chunk(self) -> _Chunk:
        return _Chunk(_take_buffer(self._capacity))

    # -- the writer thread's side ---------------------------------------------------------

    def _send(self, item: _Chunk | tuple[bytes, int, bytes] | None) -> None:
        """``item`` queued once the write in flight is done (queued even if that failed: the
        error is raised, and the queue is written by the next call), then the queue sent."""
        try:
            self._wait()
        finally:
            if item is not None:
                self._queue.append(item)
        if self._queue:
            self._in_flight = self._thread.submit(self._write_queue)

    def _wait(self) -> None:
        flying, self._in_flight = self._in_flight, None
        if flying is not None:
            flying.result()

    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._offset += len(data)

    def _write_queue(self) -> None:
        """Every queued chunk and record in order; one that fails stays first in the queue
        and the file is cut back to where it began, so writing it again leaves no gap."""
        while self._queue:
            item = self._queue[0]
            at = self._offset
            try:
                if isinstance(item, _Chunk):
                    self._write_chunk(item)
                else:
                    self._write_indexed(*item)
            except BaseException:
                self._offset = at
                try:
                    self._stream.seek(at)
                    self._stream.truncate()
                except (OSError, ValueError):
                    pass
                raise
            self._queue.pop(0)

    def _write_indexed(self, rec: bytes, opcode: int, tail: bytes) -> None:
        at = self._offset
        self._write(rec)
        entry = record(opcode, struct.pack("<QQ", at, len(rec)) + tail)
        (self._attachment_indexes if opcode == ATTACHMENT_INDEX
         else self._metadata_indexes).append(entry)

    def _write_chunk(self, chunk: _Chunk) -> None:
        with chunk.view[:chunk.size] as records:  # one call: the GIL released for all of it
            compressed = _compress(records)
        head = struct.pack("<QQQI", chunk.start, chunk.end, chunk.size, 0) + _text("zstd") \
            + struct.pack("<Q", len(compressed))
        chunk_at = self._offset
        self._write(struct.pack("<BQ", CHUNK, len(head) + len(compressed)) + head)
        self._write(compressed)
        chunk_length = self._offset - chunk_at
        offsets = []
        indexes = []
        at = self._offset
        for cid, pairs in chunk.index.items():
            body = struct.pack("<HI", cid, 8 * len(pairs)) + pairs.tobytes()
            offsets.append(struct.pack("<HQ", cid, at))
            indexes.append(record(MESSAGE_INDEX, body))
            at += 9 + len(body)
        index_data = b"".join(indexes)
        self._write(index_data)
        self._stream.flush()  # out of the file's buffer: a SIGKILL after this loses none of it
        self._chunk_indexes.append(record(CHUNK_INDEX, struct.pack(
            "<QQQQI", chunk.start, chunk.end, chunk_at, chunk_length, 10 * len(offsets))
            + b"".join(offsets) + struct.pack("<Q", len(index_data)) + _text("zstd")
            + struct.pack("<QQ", len(compressed), chunk.size)))
        chunk.view.release()
        _give_back(chunk.buf)

    def _write_summary(self) -> None:
        self._write(record(DATA_END, struct.pack("<I", 0)))
        summary_at = self._offset
        stats = struct.pack("<QHIIIIQQI", sum(self._counts.values()), len(self._schemas),
                            len(self._channels), self._attachments, self._metadata,
                            len(self._chunk_indexes), self._start or 0, self._end,
                            10 * len(self._counts)) \
            + b"".join(struct.pack("<HQ", c, n) for c, n in sorted(self._counts.items()))
        groups = [(SCHEMA, self._schemas), (CHANNEL, self._channels),
                  (STATISTICS, [record(STATISTICS, stats)]), (CHUNK_INDEX, self._chunk_indexes),
                  (ATTACHMENT_INDEX, self._attachment_indexes),
                  (METADATA_INDEX, self._metadata_indexes)]
        offsets = []
        for opcode, records in groups:
            data = b"".join(records)
            offsets.append(record(SUMMARY_OFFSET, struct.pack("<BQQ", opcode, self._offset,
                                                              len(data))))
            self._write(data)
        offsets_at = self._offset
        self._write(b"".join(offsets))
        self._write(record(FOOTER, struct.pack("<QQI", summary_at, offsets_at, 0)) + MAGIC)
        self._stream.flush()
