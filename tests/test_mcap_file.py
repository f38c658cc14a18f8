"""uvs's MCAP writer against the ``mcap`` library's readers: records, indexes and summary."""

import struct

import numpy as np
import zstandard
from mcap.reader import SeekingReader
from mcap.records import ChunkIndex

from uvs.log.mcap_file import McapFile


def _write(path, chunk_size=1 << 20, flush_every=7):
    """Three channels, 60 messages with out-of-order log times on one, a payload in parts, an
    attachment and metadata between the chunks."""
    rng = np.random.default_rng(0)
    written = []
    with open(path, "wb") as fh:
        w = McapFile(fh, chunk_size=chunk_size)
        w.start(profile="p", library="uvs test")
        schema = w.register_schema("s", "jsonschema", b"{}")
        channels = [w.register_channel(f"/t{i}", "json", schema, {"k": str(i)}) for i in range(2)]
        w.add_metadata("first", {"a": "1"})
        for k in range(60):
            if k == 30:
                channels.append(w.register_channel("/late", "octets", 0))
                w.add_attachment(5, 6, "note.txt", "text/plain", b"hello")
            channel = channels[k % len(channels)]
            t = 1000 * k + (500 if channel == 1 and k % 4 == 1 else 0)
            pixels = rng.integers(0, 255, 3000, dtype=np.uint8)
            data = (b"head", memoryview(pixels)) if k % 5 == 0 else f"{k}".encode() * 50
            joined = b"".join(data) if isinstance(data, tuple) else data
            w.add_message(channel, t, data, t + 1, sequence=k)
            written.append((channel, t, t + 1, k, joined))
            if k % flush_every == flush_every - 1:
                w.flush()
        w.add_metadata("last", {"b": "2"})
        w.finish()
    return written


def test_messages_summary_and_indexes_read_back(tmp_path):
    path = tmp_path / "a.mcap"
    written = _write(path)
    with open(path, "rb") as fh:
        reader = SeekingReader(fh)
        got = [(c.id, m.log_time, m.publish_time, m.sequence, m.data)
               for _s, c, m in reader.iter_messages(log_time_order=False)]
        assert got == written  # every message, in the order written, payloads whole
        summary = reader.get_summary()
        stats = summary.statistics
        assert stats.message_count == 60 and stats.channel_count == 3
        assert stats.schema_count == 1 and stats.chunk_count == len(summary.chunk_indexes) == 9
        assert stats.attachment_count == 1 and stats.metadata_count == 2
        assert stats.channel_message_counts == {0: 25, 1: 25, 2: 10}
        assert (stats.message_start_time, stats.message_end_time) == (0, 59000)
        assert summary.channels[0].metadata == {"k": "0"}
        assert [m.name for m in reader.iter_metadata()] == ["first", "last"]
        assert [a.data for a in reader.iter_attachments()] == [b"hello"]
        assert reader.get_header().library == "uvs test"
        raw = path.read_bytes()
        for index in summary.chunk_indexes:
            _check_chunk(raw, index)


def _record(data: bytes, at: int) -> tuple[int, bytes]:
    """The opcode and body of the MCAP record at ``at`` (spec: u8 opcode, u64 length)."""
    opcode, length = struct.unpack_from("<BQ", data, at)
    return opcode, data[at + 9:at + 9 + length]


def _check_chunk(raw: bytes, index: ChunkIndex) -> None:
    """The chunk index's offsets, sizes and times; each message index entry points at a
    message of its channel and time in the decompressed chunk, and every message has one."""
    opcode, body = _record(raw, index.chunk_start_offset)
    assert opcode == 0x06 and 9 + len(body) == index.chunk_length
    start, end, size, _crc, n = struct.unpack_from("<QQQII", body)
    assert bytes(body[32:32 + n]) == b"zstd" == index.compression.encode()
    (compressed_size,) = struct.unpack_from("<Q", body, 32 + n)
    data = zstandard.ZstdDecompressor().decompress(body[40 + n:])
    assert len(data) == size == index.uncompressed_size
    assert compressed_size == index.compressed_size == len(body) - 40 - n
    messages = {}
    at = 0
    while at < len(data):  # every record of the chunk
        opcode, rec = _record(data, at)
        if opcode == 0x05:
            channel, _seq, log_time = struct.unpack_from("<HIQ", rec)
            messages[at] = (channel, log_time)
        at += 9 + len(rec)
    assert at == len(data)
    assert (index.message_start_time, index.message_end_time) == (start, end) == \
        (min(t for _c, t in messages.values()), max(t for _c, t in messages.values()))
    indexed = {}
    chunk_end = index.chunk_start_offset + index.chunk_length
    for channel, at in index.message_index_offsets.items():
        assert chunk_end <= at < chunk_end + index.message_index_length
        opcode, rec = _record(raw, at)
        assert opcode == 0x07 and struct.unpack_from("<H", rec)[0] == channel
        pairs = np.frombuffer(rec[6:], "<u8").reshape(-1, 2)
        assert np.all(np.diff(pairs[:, 1].astype(np.int64)) > 0)  # in the chunk's order
        indexed.update({int(offset): (channel, int(t)) for t, offset in pairs})
    assert indexed == messages


def test_a_chunk_is_cut_when_it_outgrows_its_size(tmp_path):
    path = tmp_path / "b.mcap"
    written = _write(path, chunk_size=5_000, flush_every=1000)
    with open(path, "rb") as fh:
        reader = SeekingReader(fh)
        summary = reader.get_summary()
        assert len(summary.chunk_indexes) > 5
        assert [m.sequence for _s, _c, m in reader.iter_messages(log_time_order=False)] == \
            [w[3] for w in written]


def test_a_file_without_messages_is_whole(tmp_path):
    path = tmp_path / "c.mcap"
    with open(path, "wb") as fh:
        w = McapFile(fh)
        w.start()
        w.register_channel("/t", "json", w.register_schema("s", "jsonschema", b"{}"))
        w.finish()
    with open(path, "rb") as fh:
        reader = SeekingReader(fh)
        assert list(reader.iter_messages()) == []
        summary = reader.get_summary()
        assert summary.statistics.message_count == 0 and list(summary.channels) == [0]


def test_files_written_on_several_threads_keep_their_own_chunks(tmp_path):
    """The chunk buffers reused from file to file are never shared by two files at once."""
    from concurrent.futures import ThreadPoolExecutor

    def one(k):
        path = tmp_path / f"t{k}.mcap"
        payloads = [bytes([k, i % 256]) * 20_000 for i in range(40)]
        with open(path, "wb") as fh:
            w = McapFile(fh, chunk_size=100_000)
            w.start()
            channel = w.register_channel("/t", "octets", 0)
            for i, data in enumerate(payloads):
                w.add_message(channel, i, data, i, sequence=i)
                if i % 5 == 4:
                    w.flush()
            w.finish()
        with open(path, "rb") as fh:
            got = [m.data for _s, _c, m in SeekingReader(fh).iter_messages()]
        return got == payloads

    with ThreadPoolExecutor(4) as pool:
        assert all(pool.map(one, range(12)))


def _write_in_child(path):
    _write(path)


def test_a_forked_child_writes_its_own_files(tmp_path):
    """The process's one writer thread does not exist in a forked child (a bench's workers):
    the child starts its own, instead of queueing its chunks for a thread that never runs."""
    import multiprocessing

    written = _write(tmp_path / "parent.mcap")  # the parent's writer thread is started
    child = multiprocessing.get_context("fork").Process(
        target=_write_in_child, args=(tmp_path / "child.mcap",))
    child.start()
    child.join(timeout=60)
    if child.exitcode is None:
        child.kill()
    assert child.exitcode == 0
    for name in ("parent.mcap", "child.mcap"):
        with open(tmp_path / name, "rb") as fh:
            got = [(c.id, m.log_time, m.data) for _s, c, m in SeekingReader(fh).iter_messages(
                log_time_order=False)]
        assert got == [(c, t, d) for c, t, _p, _k, d in written]
