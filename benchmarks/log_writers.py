"""A logged move through uvs's MCAP writer (uvs.log.mcap_file: Python, each chunk compressed in
one zstd call on a background thread) against the same run log written by the Foxglove SDK's
Rust writer (``foxglove.open_mcap``, zstd as messages arrive), interleaved; prints medians.

    python benchmarks/log_writers.py [--spec experiments/fig3a.yaml] [--repeats 9]
                                     [--methods calibration,perturbation,broyden]
                                     [--report F.md]

Both write every topic of a run log (the SDK numbers each channel's messages itself, so its
sequences are not the move numbers uvs writes); the check at the start writes one run with
each and compares their topics and message counts. The stages are benchmarks/move_cost.py's.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from collections import Counter
from pathlib import Path

from foxglove.mcap import MCAPCompression, MCAPWriteOptions
from mcap.reader import make_reader

import foxglove

sys.path.insert(0, str(Path(__file__).resolve().parent))  # move_cost.py beside it

import move_cost  # noqa: E402

import uvs.log.writer as uvs_writer  # noqa: E402
from uvs.bench.published import Table  # noqa: E402
from uvs.bench.trials import with_method  # noqa: E402
from uvs.log import RunLog  # noqa: E402
from uvs.runs.run import Run  # noqa: E402
from uvs.spec.schema import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


class SdkWriter:
    """The calls RunLog makes of ``mcap.writer.Writer``, on the Foxglove SDK's writer (its own
    context, zstd, chunks cut by ``flush``)."""

    def __init__(self, path: Path):
        self.context = foxglove.Context()
        options = MCAPWriteOptions(compression=MCAPCompression.Zstd, chunk_size=8 << 20,
                                   calculate_chunk_crcs=False, compression_threads=0)
        self.file = foxglove.open_mcap(path, allow_overwrite=True, context=self.context,
                                       writer_options=options)
        self.schemas: list[tuple[str, str, bytes]] = []
        self.channels: list = []

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        self.schemas.append((name, encoding, data))
        return len(self.schemas)

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        name, encoding, data = self.schemas[schema_id - 1]
        self.channels.append(foxglove.Channel(
            topic, message_encoding=message_encoding, context=self.context,
            schema=foxglove.Schema(name=name, encoding=encoding, data=data)))
        return len(self.channels) - 1

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        if isinstance(data, tuple):  # an image's parts
            data = b"".join(data)
        self.channels[channel_id].log(data, log_time=log_time)

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self.file.write_metadata(name, dict(data))

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str,
                       data: bytes) -> None:
        self.file.attach(log_time=log_time, create_time=create_time, name=name,
                         media_type=media_type, data=data)

    def flush(self) -> None:
        self.file.flush()

    def finish(self) -> None:
        self.file.close()


class _NoStream:
    """The SDK writes its file itself: RunLog's stream calls do nothing."""

    def flush(self) -> None:
        pass

    def close(self) -> None:
        pass


PYTHON_OPEN = uvs_writer._open


def sdk_open(path: Path, meta: dict[str, str], chunk_size: int = 0):
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = SdkWriter(path)
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from mcap_protobuf.schema import build_file_descriptor_set

    image = writer.register_schema("foxglove.RawImage", "protobuf",
                                   build_file_descriptor_set(RawImage).SerializeToString())
    return _NoStream(), writer, image


WRITERS = {"uvs (its own MCAP writer, Python)": PYTHON_OPEN, "Foxglove SDK (Rust)": sdk_open}


def counts(path: Path) -> Counter:
    with open(path, "rb") as fh:
        return Counter(c.topic for _s, c, _m in make_reader(fh).iter_messages())


def same_topics(spec, text: str) -> None:
    """One perturbation run logged by each writer: the same topics and message counts."""
    spec = with_method(spec, "perturbation")
    found = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, opener in WRITERS.items():
            uvs_writer._open = opener
            run = Run(spec)
            path = Path(tmp) / f"{len(found)}.mcap"
            log = RunLog(path, text, {"spec_name": spec.name}, "perturbation",
                         run.robot.actuators.names, spec.layout().labels())
            for move in run.moves():
                log.write(move)
            log.close({"status": "done"}, 0)
            found.append(counts(path))
            print(f"{name}: {sum(found[-1].values())} messages on {len(found[-1])} topics")
    uvs_writer._open = PYTHON_OPEN
    if found[0] != found[1]:
        raise SystemExit(f"the writers' logs differ: {found[0]} against {found[1]}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "experiments/fig3a.yaml"))
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--methods", default="calibration,perturbation,broyden")
    ap.add_argument("--report")
    args = ap.parse_args()
    spec, text = load_spec(args.spec)
    same_topics(spec, text)
    table = Table(f"| {spec.name}, {spec.features}, logging on (medians of {args.repeats}, "
                  "interleaved) | writer | ms a move | log, ms a move | log share | kB a move |",
                  "| --- | --- | --- | --- | --- | --- |", timed=True)
    table.seeds.append(str(spec.seed))
    try:
        for method in args.methods.split(","):
            rows: dict[str, list[dict[str, float]]] = {name: [] for name in WRITERS}
            for _ in range(args.repeats):
                for name, opener in WRITERS.items():
                    uvs_writer._open = opener
                    rows[name].append(move_cost.once(spec, text, method))
            for name, runs in rows.items():
                med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
                table.add(f"| {method} | {name} | {med['total_ms']:.3f} | {med['log_ms']:.3f} | "
                          f"{100 * med['log_share']:.0f}% | {med['bytes_per_move'] / 1e3:.2f} |")
    finally:
        uvs_writer._open = PYTHON_OPEN
    table.report(args.report)


if __name__ == "__main__":
    main()
