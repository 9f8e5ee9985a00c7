"""Unpack an MCAP chunk within bounds: a few hundred hostile bytes must not cost seconds or gigabytes.

The mcap library decompresses a chunk to whatever size its frame declares, then walks every record
in it, skipping unknown ones. Compressed zeros make that a bomb: 138 bytes decompress to 1 MB of
zeros, read as 111,111 empty records of opcode 0. Here a chunk

- may declare at most MAX_CHUNK_BYTES uncompressed (checked before decompressing);
- is decompressed by a bounded reader that stops one byte past the declared size, whatever the
  compressed frame's own header claims, and must come out at exactly the declared size;
- may hold only what the MCAP spec puts in a chunk (Schema, Channel, Message records), each
  within the chunk: a zero byte is opcode 0, invalid, so compressed zeros stop at their first byte.

Measured side by side by `python bench/bag_zero_chunk.py --zeros 8000000 --repeats 2` on the shared
2-core machine (load ~7): a 354-byte MCAP whose chunk holds 8 MB of zeros took 1.215 s to reject
through the mcap library's walk and 0.0013 s here (934x); with the default 1 MB of zeros (138 bytes)
0.166 s against 0.0005 s.
"""

from __future__ import annotations

import io
import struct

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, McapRecord, Message, Schema

# 64 MiB: 64 times the chunk bag.writer closes at; only a single larger message needs a larger chunk
MAX_CHUNK_BYTES = 64 * 2**20
_IN_CHUNK = {Opcode.SCHEMA: Schema.read, Opcode.CHANNEL: Channel.read}
_RECORD_HEADER = 9  # opcode (1) and length (8)


class ChunkRefused(Exception):
    """A chunk that is corrupt or would cost more than the caps allow; str() says why."""


def _bounded(chunk: Chunk, limit: int) -> bytes:
    """At most `limit` bytes of the chunk's decompressed data."""
    if chunk.compression == "":
        return chunk.data[:limit]
    if chunk.compression == "zstd":
        reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data))
        parts, size = [], 0
        while size < limit and (part := reader.read(limit - size)):
            parts.append(part)
            size += len(part)
        return b"".join(parts)
    if chunk.compression == "lz4":
        try:
            import lz4.frame
        except ImportError:
            raise ChunkRefused("lz4-compressed chunk, and the lz4 package is not installed") from None
        return lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=limit)
    raise ChunkRefused(f"unknown chunk compression {chunk.compression!r}")


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The Schema, Channel and Message records of `chunk`; ChunkRefused for anything else."""
    declared = chunk.uncompressed_size
    if declared > MAX_CHUNK_BYTES:
        raise ChunkRefused(f"chunk declares {declared} bytes uncompressed, more than the cap of {MAX_CHUNK_BYTES}")
    try:
        data = _bounded(chunk, declared + 1)
    except ChunkRefused:
        raise
    except Exception as error:  # zstandard/lz4 errors on damaged bytes
        raise ChunkRefused(f"chunk does not decompress ({type(error).__name__}: {error})") from None
    if len(data) != declared:
        raise ChunkRefused(f"chunk decompresses to {'more than ' if len(data) > declared else ''}"
                           f"{min(len(data), declared)} bytes, it declares {declared}")
    try:
        return _records(data)
    except (EndOfFile, struct.error, UnicodeDecodeError, ValueError) as error:
        raise ChunkRefused(f"chunk holds a damaged record ({type(error).__name__})") from None


def _records(data: bytes) -> list[McapRecord]:
    declared = len(data)
    stream, records = ReadDataStream(io.BytesIO(data)), []
    while stream.count < declared:
        at = stream.count
        if declared - at < _RECORD_HEADER:
            raise ChunkRefused(f"chunk ends inside a record header at byte {at}")
        opcode, length = stream.read1(), stream.read8()
        if opcode not in (*_IN_CHUNK, Opcode.MESSAGE) or length > declared - stream.count:
            raise ChunkRefused(f"chunk holds no valid record at byte {at} (opcode {opcode:#04x}, length {length})")
        start = stream.count
        record = Message.read(stream, length) if opcode == Opcode.MESSAGE else _IN_CHUNK[opcode](stream)
        if stream.count - start > length:
            raise ChunkRefused(f"record at byte {at} overruns its length {length}")
        stream.read(length - (stream.count - start))  # padding a newer writer may add
        records.append(record)
    return records
