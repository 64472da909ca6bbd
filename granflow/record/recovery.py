"""Scanning an MCAP record record by record, to read what a killed writer left.

One pass over the data section stops at the first record that is incomplete or damaged;
everything before it is usable, which for a granflow record means every chunk but the one
the writer was filling (see ``writer``).
"""

from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk

from .schema import METADATA_RUN

MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Recovery:
    """How much of a record was read: everything (``complete``) or up to the first
    incomplete record of a file whose writer was killed."""

    complete: bool
    file_bytes: int
    valid_bytes: int
    chunks: int
    attachments: int
    messages: dict[str, int]
    last_step: int | None
    stopped: str | None = None

    @property
    def lost_bytes(self) -> int:
        """Bytes after the last complete record (the open chunk of a killed writer)."""
        return self.file_bytes - self.valid_bytes


@dataclass(frozen=True)
class AttachmentRef:
    """Where an attachment's record lies in the file, and what it is called."""

    offset: int  # of the record's content
    length: int
    name: str
    media_type: str
    log_time: int


@dataclass
class ChannelInfo:
    """A channel's topic, message encoding and schema name."""

    topic: str
    encoding: str
    schema: str


@dataclass
class Scan:
    """What one pass over the data section found, in file order."""

    header: Header | None = None
    chunks: list[tuple[int, int]] = field(default_factory=list)  # (content offset, length)
    attachments: list[AttachmentRef] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    first: dict[str, tuple[Message, ChannelInfo]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    last_seq: tuple[int, int] | None = None  # (log time, sequence) of the latest message


def step_of(log_time: int, sequence: int, dt: float) -> int:
    """The step of a message: its sequence number (step mod 2**32), unwrapped with the log
    time (the simulated time in ns)."""
    approx = log_time * 1e-9 / dt
    return int(sequence + 2**32 * round((approx - sequence) / 2**32))


def chunk_records(content: bytes) -> list[Any]:
    """The records of one chunk record's content, CRC-checked."""
    chunk = Chunk.read(ReadDataStream(BytesIO(content)))
    return breakup_chunk(chunk, validate_crc=True)


def read_exact(handle: BinaryIO, offset: int, length: int) -> bytes:
    """``length`` bytes at ``offset``; raises ValueError if the file holds fewer."""
    handle.seek(offset)
    data = handle.read(length)
    if len(data) != length:
        raise ValueError(f"short read at byte {offset}")
    return data


def attachment_data(handle: BinaryIO, ref: AttachmentRef) -> bytes:
    """The data of an attachment record, CRC-checked."""
    content = read_exact(handle, ref.offset, ref.length)
    head = 16 + 4 + len(ref.name.encode()) + 4 + len(ref.media_type.encode())
    (size,) = struct.unpack_from("<Q", content, head)
    data = content[head + 8 : head + 8 + size]
    (crc,) = struct.unpack_from("<I", content, head + 8 + size)
    if crc and zlib.crc32(content[: head + 8 + size]) != crc:
        raise ValueError(f"attachment {ref.name} fails its CRC")
    return data


def scan(path: Path) -> tuple[Scan, Recovery]:
    """One pass over the data section, record by record, stopping at the first record that
    is incomplete or damaged (what a killed writer leaves at the end)."""
    found = Scan()
    size = path.stat().st_size
    stopped: str | None = None
    complete = False
    with open(path, "rb") as handle:
        if handle.read(8) != MAGIC:
            raise ValueError(f"{path}: not an MCAP file")
        pos = 8
        while True:
            head = handle.read(9)
            if len(head) < 9:
                stopped = (
                    "file ends inside a record header"
                    if head
                    else "file ends after a whole record: the writer did not finish"
                )
                break
            opcode, length = struct.unpack("<BQ", head)
            if pos + 9 + length > size:
                stopped = f"incomplete record (opcode {opcode:#04x}) at byte {pos}"
                break
            if opcode == Opcode.DATA_END:
                pos += 9 + length
                complete = _has_footer(handle, size)
                stopped = None if complete else "data section ends without a footer"
                break
            content = handle.read(length)
            try:
                _take(found, opcode, content, pos + 9)
            except Exception as exc:  # a damaged record ends the usable part
                stopped = f"damaged record (opcode {opcode:#04x}) at byte {pos}: {exc}"
                break
            pos += 9 + length
    last_step = None
    run = found.metadata.get(METADATA_RUN)
    if found.last_seq is not None and run is not None:
        dt = float(json.loads(run["scene"])["scene"]["dt"])
        last_step = step_of(*found.last_seq, dt)
    recovery = Recovery(
        complete=complete,
        file_bytes=size,
        valid_bytes=size if complete else pos,
        chunks=len(found.chunks),
        attachments=len(found.attachments),
        messages=dict(found.counts),
        last_step=last_step,
        stopped=stopped,
    )
    return found, recovery


def _has_footer(handle: BinaryIO, size: int) -> bool:
    if size < 8 + 9 + 20 + 8:
        return False
    handle.seek(size - 8 - 29)
    tail = handle.read(37)
    return tail[0] == Opcode.FOOTER and tail[-8:] == MAGIC


def _take(found: Scan, opcode: int, content: bytes, offset: int) -> None:
    stream = ReadDataStream(BytesIO(content))
    if opcode == Opcode.HEADER:
        found.header = Header.read(stream)
    elif opcode == Opcode.CHUNK:
        schemas: dict[int, str] = {}
        for record in chunk_records(content):
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                found.channels[record.id] = ChannelInfo(
                    record.topic, record.message_encoding, schemas.get(record.schema_id, "")
                )
            elif isinstance(record, Message):
                channel = found.channels.get(record.channel_id)
                if channel is None:
                    continue
                found.counts[channel.topic] = found.counts.get(channel.topic, 0) + 1
                found.first.setdefault(channel.topic, (record, channel))
                if found.last_seq is None or record.log_time >= found.last_seq[0]:
                    found.last_seq = (record.log_time, record.sequence)
        found.chunks.append((offset, len(content)))
    elif opcode == Opcode.METADATA:
        record = Metadata.read(stream)
        found.metadata[record.name] = dict(record.metadata)
    elif opcode == Opcode.ATTACHMENT:
        log_time, _create_time = stream.read8(), stream.read8()
        name, media_type = stream.read_prefixed_string(), stream.read_prefixed_string()
        found.attachments.append(AttachmentRef(offset, len(content), name, media_type, log_time))
    elif opcode == Opcode.CHANNEL:
        record = Channel.read(stream)
        found.channels[record.id] = ChannelInfo(record.topic, record.message_encoding, "")
    # schemas outside chunks: granflow writes them inside, and their names are not needed
