"""Finding what an MCAP record still holds: complete, cut short by a killed writer, or
damaged in the middle.

A complete file is read through its summary section (CRC-checked): the chunk, attachment and
metadata indexes say where each record lies, and each is checked on its own (chunks and
attachments carry CRCs), so a damaged record costs that record alone. Without a readable
summary (a killed writer leaves none) the data section is read record by record, and past a
damaged record the scan resynchronises at the next record that parses and passes its CRC.
What a killed writer leaves at the end (the chunk it was filling) is "cut short", not damage.
"""

from __future__ import annotations

import json
import mmap
import re
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any, BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
)
from mcap.stream_reader import breakup_chunk

from .schema import METADATA_RUN, checkpoint_step

MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")  # a record's opcode and content length
_FOOTER = 9 + 20  # the footer record, before the closing magic
_OPCODES = frozenset(int(op) for op in Opcode)
_CANDIDATES = re.compile(b"[\x06\x09\x0c\x0f]")  # chunk, attachment, metadata, data end
_COMPRESSIONS = ("zstd", "lz4", "")
_LARGEST_CHUNK = 1 << 32  # an uncompressed size beyond this is read as damage
_KINDS = {Opcode.CHUNK: "chunk", Opcode.ATTACHMENT: "attachment", Opcode.METADATA: "metadata"}


@dataclass(frozen=True)
class Damage:
    """A stretch of the file that could not be used: where it starts (the byte of its
    record's opcode), how long it is and what it held, as far as that is known."""

    offset: int
    length: int
    what: str  # "chunk", "attachment NAME", "metadata NAME", "summary section" or "bytes"

    @property
    def checkpoint(self) -> int | None:
        """The step of the checkpoint this was, if it was one."""
        name = self.what.removeprefix("attachment ")
        return checkpoint_step(name) if self.what.startswith("attachment ") else None

    def __str__(self) -> str:
        if self.checkpoint is not None:
            return f"damaged checkpoint at step {self.checkpoint} skipped (byte {self.offset})"
        if self.what == "summary section":
            return f"summary section damaged (byte {self.offset}): read record by record"
        if self.what == "bytes":
            return f"{self.length} unreadable bytes skipped at byte {self.offset}"
        return f"damaged {self.what} skipped (byte {self.offset})"


@dataclass(frozen=True)
class Recovery:
    """How much of a record was usable: whether its writer finished it (``complete``), where
    a file cut short stops being readable, and what was damaged on the way."""

    complete: bool
    file_bytes: int
    valid_bytes: int  # where the readable data ends: the file's size unless cut short
    chunks: int  # intact chunks, the ones read
    attachments: int  # intact attachments
    messages: dict[str, int]
    last_step: int | None
    stopped: str | None = None  # why a file cut short stops being readable
    damaged: tuple[Damage, ...] = ()
    chunks_listed: int | None = None  # chunks in the file's chunk index, where it has one

    @property
    def lost_bytes(self) -> int:
        """Bytes after the last readable record (the open chunk of a killed writer)."""
        return self.file_bytes - self.valid_bytes

    @property
    def intact(self) -> bool:
        """Whether the whole file was read: complete, and nothing damaged."""
        return self.complete and not self.damaged

    def damaged_checkpoints(self) -> list[int]:
        """Steps of the checkpoints found damaged, by step."""
        return sorted(d.checkpoint for d in self.damaged if d.checkpoint is not None)

    def describe(self) -> str:
        """What of the file was used, in one line, e.g. ``damaged: used 11 of 12 chunks; 1
        damaged chunk skipped at byte N``."""
        state = []
        if not self.complete:
            state.append(
                f"cut short at byte {self.valid_bytes} of {self.file_bytes} "
                "(its writer stopped: a killed run or a full disk)"
            )
        if self.damaged:
            state.append("damaged")
        listed = "" if self.chunks_listed is None else f" of {self.chunks_listed}"
        parts = [f"used {self.chunks}{listed} chunks"]
        chunks = [d.offset for d in self.damaged if d.what == "chunk"]
        if chunks:
            s, where = ("", "byte") if len(chunks) == 1 else ("s", "bytes")
            places = ", ".join(str(offset) for offset in chunks)
            parts.append(f"{len(chunks)} damaged chunk{s} skipped at {where} {places}")
        parts += [str(d) for d in self.damaged if d.what != "chunk"]
        return f"{' and '.join(state) or 'intact'}: {'; '.join(parts)}"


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
    """What the intact records hold, in file order."""

    header: Header | None = None
    chunks: list[tuple[int, int]] = field(default_factory=list)  # (content offset, length)
    attachments: list[AttachmentRef] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    schemas: dict[int, str] = field(default_factory=dict)
    first: dict[str, tuple[Message, ChannelInfo]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    last_seq: tuple[int, int] | None = None  # (log time, sequence) of the latest message


def step_of(log_time: int, sequence: int, dt: float) -> int:
    """The step of a message: its sequence number (step mod 2**32), unwrapped with the log
    time (the simulated time in ns)."""
    approx = log_time * 1e-9 / dt
    return int(sequence + 2**32 * round((approx - sequence) / 2**32))


def chunk_records(content: bytes, require_crc: bool = False) -> list[Any]:
    """The records of one chunk record's content, CRC-checked; raises ValueError (or the
    decompressor's error) for a chunk that is damaged, or has no CRC when ``require_crc``."""
    start, end, size, crc, name_length = struct.unpack_from("<QQQII", content)
    compression = content[32 : 32 + name_length].decode()
    (data_length,) = struct.unpack_from("<Q", content, 32 + name_length)
    data_start = 40 + name_length
    if compression not in _COMPRESSIONS or data_start + data_length != len(content):
        raise ValueError("chunk fields do not fit the record")
    if size > _LARGEST_CHUNK or (crc == 0 and require_crc):
        raise ValueError("chunk without a believable size or CRC")
    chunk = Chunk(
        compression=compression,
        data=content[data_start:],
        message_end_time=end,
        message_start_time=start,
        uncompressed_crc=crc,
        uncompressed_size=size,
    )
    return breakup_chunk(chunk, validate_crc=True)


def attachment_ref(content: bytes, offset: int, require_crc: bool = False) -> AttachmentRef:
    """An attachment record's name and place, after checking its CRC; raises ``Damaged``
    (naming it, where its name is readable) for one that fails."""
    log_time, _create_time, name_length = struct.unpack_from("<QQI", content)
    name = content[20 : 20 + name_length].decode()
    pos = 20 + name_length
    (media_length,) = struct.unpack_from("<I", content, pos)
    media_type = content[pos + 4 : pos + 4 + media_length].decode()
    pos += 4 + media_length
    (size,) = struct.unpack_from("<Q", content, pos)
    end = pos + 8 + size
    if end + 4 != len(content):
        raise Damaged(f"attachment {name}", "fields do not fit the record")
    (crc,) = struct.unpack_from("<I", content, end)
    if (crc == 0 and require_crc) or (crc and zlib.crc32(content[:end]) != crc):
        raise Damaged(f"attachment {name}", f"attachment {name} fails its CRC")
    return AttachmentRef(offset, len(content), name, media_type, log_time)


class Damaged(ValueError):
    """A record that fails its checks, with what it was (``Damage.what``)."""

    def __init__(self, what: str, reason: str) -> None:
        super().__init__(reason)
        self.what = what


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
    attachment_ref(content, ref.offset)
    head = 16 + 4 + len(ref.name.encode()) + 4 + len(ref.media_type.encode())
    (size,) = struct.unpack_from("<Q", content, head)
    return content[head + 8 : head + 8 + size]


def scan(path: Path) -> tuple[Scan, Recovery]:
    """Every intact record of the file at ``path``: through its summary section where that
    is readable, else record by record (see the module's description)."""
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as handle:
        if handle.read(len(MAGIC)) != MAGIC:
            raise ValueError(f"{path}: not an MCAP file")
        with mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as data:
            return _Scanner(data, size).run()


class _Scanner:
    """One reading of a file mapped in memory."""

    def __init__(self, data: mmap.mmap, size: int) -> None:
        self.data, self.size = data, size
        self.found = Scan()
        self.damaged: list[Damage] = []
        self.footer = _footer(data, size)

    def run(self) -> tuple[Scan, Recovery]:
        index = self._summary()
        stopped: str | None = None
        if index is not None:
            self._indexed(*index)
            complete, valid = True, self.size
        else:
            if self.footer is not None and self.footer[0]:
                start = self.footer[0]
                self.damaged.append(Damage(start, self.size - start, "summary section"))
            valid, stopped, complete = self._linear()
        found = self.found
        last_step = None
        run = found.metadata.get(METADATA_RUN)
        if found.last_seq is not None and run is not None:
            dt = float(json.loads(run["scene"])["scene"]["dt"])
            last_step = step_of(*found.last_seq, dt)
        recovery = Recovery(
            complete=complete,
            file_bytes=self.size,
            valid_bytes=valid,
            chunks=len(found.chunks),
            attachments=len(found.attachments),
            messages=dict(found.counts),
            last_step=last_step,
            stopped=stopped,
            damaged=tuple(sorted(self.damaged, key=lambda d: d.offset)),
            chunks_listed=None if index is None else len(index[0]),
        )
        return found, recovery

    # -- through the summary section ----------------------------------------------------------
    def _summary(self) -> tuple[list[ChunkIndex], list[tuple[int, int, str]]] | None:
        """The chunk index and the places of the attachments and metadata, from a summary
        section that passes its CRC; None where there is none to trust."""
        if self.footer is None or not self.footer[0]:
            return None
        start, crc = self.footer
        end = self.size - len(MAGIC) - _FOOTER
        if not len(MAGIC) < start <= end:
            return None
        if crc and zlib.crc32(self.data[start : end + 9 + 16]) != crc:
            return None
        chunks: list[ChunkIndex] = []
        others: list[tuple[int, int, str]] = []  # (offset, length, what)
        channels: list[Channel] = []
        try:
            pos = start
            while pos < end:
                opcode, length = _HEAD.unpack_from(self.data, pos)
                stream = ReadDataStream(BytesIO(self.data[pos + 9 : pos + 9 + length]))
                if opcode == Opcode.CHUNK_INDEX:
                    chunks.append(ChunkIndex.read(stream))
                elif opcode == Opcode.ATTACHMENT_INDEX:
                    item = AttachmentIndex.read(stream)
                    others.append((item.offset, item.length, f"attachment {item.name}"))
                elif opcode == Opcode.METADATA_INDEX:
                    meta = MetadataIndex.read(stream)
                    others.append((meta.offset, meta.length, f"metadata {meta.name}"))
                elif opcode == Opcode.SCHEMA:
                    schema = Schema.read(stream)
                    self.found.schemas[schema.id] = schema.name
                elif opcode == Opcode.CHANNEL:
                    channels.append(Channel.read(stream))
                pos += 9 + length
        except Exception:  # a summary that passes its CRC but does not parse
            return None
        for channel in channels:
            schema_name = self.found.schemas.get(channel.schema_id, "")
            info = ChannelInfo(channel.topic, channel.message_encoding, schema_name)
            self.found.channels[channel.id] = info
        return chunks, others

    def _indexed(self, chunks: list[ChunkIndex], others: list[tuple[int, int, str]]) -> None:
        places = [(c.chunk_start_offset, c.chunk_length, "chunk") for c in chunks] + others
        for offset, length, what in sorted(places):
            try:
                opcode, content_length = _HEAD.unpack_from(self.data, offset)
                if content_length != length - 9 or offset + length > self.size:
                    raise ValueError("the record is not where the index says")
                self._take(opcode, self.data[offset + 9 : offset + length], offset + 9)
            except Exception:  # each record by itself: the others are still good
                self.damaged.append(Damage(offset, length, what))

    # -- record by record ------------------------------------------------------------------------
    def _linear(self) -> tuple[int, str | None, bool]:
        """Read the data section in order; returns where the readable part ends, why it
        ends early (None if it does not) and whether the file is complete."""
        data, size = self.data, self.size
        pos = len(MAGIC)
        while True:
            if pos + 9 > size:
                why = "file ends inside a record header" if pos < size else "file ends after"
                if pos == size:
                    why += " a whole record: the writer did not finish"
                return pos, why, False
            opcode, length = _HEAD.unpack_from(data, pos)
            end = pos + 9 + length
            fits = opcode in _OPCODES and end <= size
            if fits and opcode == Opcode.DATA_END:
                if self.footer is not None:
                    return size, None, True
                return end, "data section ends without a footer", False
            what = "bytes"
            if fits:
                try:
                    self._take(opcode, data[pos + 9 : end], pos + 9)
                    pos = end
                    continue
                except Damaged as exc:
                    what = exc.what
                except Exception:
                    what = _KINDS.get(opcode, what)
            after = self._resync(pos + 1)
            if after is None:
                if opcode in _OPCODES and end > size:  # what a killed writer leaves
                    return pos, f"incomplete record (opcode {opcode:#04x}) at byte {pos}", False
                self.damaged.append(Damage(pos, size - pos, what if fits else "bytes"))
                return pos, f"damaged record at byte {pos}, nothing readable after it", False
            self.damaged.append(
                Damage(pos, after - pos, what if fits and end <= after else "bytes")
            )
            pos = after

    def _resync(self, start: int) -> int | None:
        """The first place from ``start`` on where a record begins that parses and passes
        its CRC (a metadata record, which has none, must parse exactly and be followed by a
        record); None if there is none."""
        data, size = self.data, self.size
        for match in _CANDIDATES.finditer(data, start):
            pos = match.start()
            if pos + 9 > size:
                return None
            opcode, length = _HEAD.unpack_from(data, pos)
            end = pos + 9 + length
            if end > size:
                continue
            if opcode == Opcode.DATA_END:
                if length == 4 and self.footer is not None:
                    return pos
                continue
            content = data[pos + 9 : end]
            try:
                if opcode == Opcode.CHUNK:
                    chunk_records(content, require_crc=True)
                elif opcode == Opcode.ATTACHMENT:
                    attachment_ref(content, pos + 9, require_crc=True)
                elif not (_metadata(content).name and self._followed(end)):
                    continue
            except Exception:
                continue
            return pos
        return None

    def _followed(self, pos: int) -> bool:
        """Whether a record (or the start of one, in a file cut short) begins at ``pos``."""
        return pos == self.size or self.data[pos] in _OPCODES

    # -- one record --------------------------------------------------------------------------
    def _take(self, opcode: int, content: bytes, offset: int) -> None:
        found = self.found
        if opcode == Opcode.HEADER:
            found.header = Header.read(ReadDataStream(BytesIO(content)))
        elif opcode == Opcode.CHUNK:
            records = chunk_records(content)
            for record in records:
                if isinstance(record, Schema):
                    found.schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    self._channel(record)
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
            record = _metadata(content)
            found.metadata[record.name] = dict(record.metadata)
        elif opcode == Opcode.ATTACHMENT:
            found.attachments.append(attachment_ref(content, offset))
        elif opcode == Opcode.CHANNEL:
            self._channel(Channel.read(ReadDataStream(BytesIO(content))))
        elif opcode == Opcode.SCHEMA:
            schema = Schema.read(ReadDataStream(BytesIO(content)))
            found.schemas[schema.id] = schema.name

    def _channel(self, record: Channel) -> None:
        schema = self.found.schemas.get(record.schema_id, "")
        self.found.channels[record.id] = ChannelInfo(record.topic, record.message_encoding, schema)


def _metadata(content: bytes) -> Metadata:
    """A metadata record that uses its content exactly; raises ValueError otherwise."""
    stream = ReadDataStream(BytesIO(content))
    record: Metadata = Metadata.read(stream)  # mcap's read is unannotated
    if stream.count != len(content):
        raise ValueError("metadata fields do not fit the record")
    return record


def _footer(data: mmap.mmap, size: int) -> tuple[int, int] | None:
    """(summary start, summary CRC) of an intact footer at the end of the file, else None."""
    at = size - len(MAGIC) - _FOOTER
    if at < len(MAGIC) or data[size - len(MAGIC) :] != MAGIC:
        return None
    opcode, length = _HEAD.unpack_from(data, at)
    if opcode != Opcode.FOOTER or length != 20:
        return None
    start, _offsets, crc = struct.unpack_from("<QQI", data, at + 9)
    return (start, crc) if start < at else None
