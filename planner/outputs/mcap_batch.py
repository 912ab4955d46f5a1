"""An MCAP writer that takes a block of messages at once: the same file, byte for byte, as the
``mcap`` package's :class:`mcap.writer.Writer` with its defaults (zstd chunks of 1 MiB, every
index, schemas and channels repeated in the summary, statistics, summary offsets, CRCs; no data
section CRC), given the same calls one message at a time.

Why this exists: the MCAP log (:mod:`planner.outputs.mcap_log`) has three messages per trajectory
sample. mcap-python's ``Writer.add_message`` costs ~7.5 us a message in Python (a record
dataclass, five ``struct.pack`` calls, a seek, the chunk and statistics bookkeeping): ~45 ms of
the paper job's 6,000 messages (measured warm, compression apart), a third of the log's cold
write, and its import another 15-20 ms (``importlib.metadata`` for its version string, the record
dataclasses); the cold ``trajectory.mcap`` phase of ``sixr plan`` went from 128 to 96 ms. Here
:meth:`BatchWriter.add_messages` lays a block of records out as one byte matrix with numpy
(headers and bodies side by side), cuts the chunks where the library would (after the first
message that takes a chunk over ``chunk_size``), and writes each channel's message index as one
array, and compresses each closed chunk on a thread while the next one is laid out
(:class:`_Compression`; zstandard releases the GIL). Every record is the MCAP specification's
(https://mcap.dev/spec), in mcap-python 0.26's order and layout; ``tests/outputs/test_outputs_mcap_batch.py`` holds the bytes to the library's
own writer driven through :class:`LibraryWriter` (the reference path).

API: :class:`BatchWriter` (``start``, ``register_schema``, ``register_channel``, ``add_message``,
``add_messages``, ``add_metadata``, ``add_attachment``, ``finish``: mcap-python's names and
arguments, and ``add_messages`` for a block) and :class:`LibraryWriter` (the same methods on
mcap-python's ``Writer``, ``add_messages`` one message at a time).
"""

from __future__ import annotations

import struct
import threading
import zlib

import numpy as np

MAGIC = b"\x89MCAP0\r\n"
#: mcap-python's default chunk size (bytes of uncompressed records before a chunk is closed)
CHUNK_SIZE = 1024 * 1024

# record opcodes (https://mcap.dev/spec#opcodes)
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08
ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA, METADATA_INDEX, SUMMARY_OFFSET, DATA_END = (
    0x09, 0x0A, 0x0B, 0x0C, 0x0D, 0x0E, 0x0F)

_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
#: a message record's bytes before its data: opcode, length, channel id, sequence, log and publish time
MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8


def _record(opcode: int, body: bytes) -> bytes:
    return bytes((opcode,)) + _U64.pack(len(body)) + body


def _string(s: str) -> bytes:
    b = s.encode()
    return _U32.pack(len(b)) + b


def _string_map(m: dict) -> bytes:
    body = b"".join(_string(k) + _string(v) for k, v in m.items())
    return _U32.pack(len(body)) + body


class _Chunk:
    """The open chunk: its records (pieces of bytes), their length, its message time range and
    the message index per channel (channel id -> lists of log times and offsets, in the order of
    each channel's first message in the chunk)."""

    def __init__(self) -> None:
        self.pieces: list[bytes] = []
        self.count = 0
        self.messages = 0
        self.start_time = 0
        self.end_time = 0
        self.index: dict[int, tuple[list, list]] = {}

    def add(self, data: bytes) -> None:
        self.pieces.append(data)
        self.count += len(data)

    def times(self, lo: int, hi: int, n: int) -> None:
        """``n`` messages with log times in ``[lo, hi]`` were added."""
        self.start_time = lo if self.messages == 0 else min(self.start_time, lo)
        self.end_time = max(self.end_time, hi)
        self.messages += n

    def indexed(self, channel: int, log_times, offsets) -> None:
        ts, offs = self.index.setdefault(channel, ([], []))
        ts.append(log_times)
        offs.append(offsets)


class BatchWriter:
    """An MCAP file on the binary stream ``f`` (module docstring): mcap-python's
    ``Writer(f, compression=CompressionType.ZSTD)`` with its other defaults, and
    :meth:`add_messages` for a block of messages."""

    def __init__(self, f, chunk_size: int = CHUNK_SIZE) -> None:
        self._f = f
        self._chunk_size = chunk_size
        self._chunk = _Chunk()
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._attachment_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._counts: dict[int, int] = {}          # channel id -> messages, in first-message order
        self._messages = 0
        self._start_time = 0
        self._end_time = 0
        self._attachments = 0
        self._metadata = 0
        self._chunks = 0
        self._pending: tuple | None = None        # (chunk, its records, their _Compression): not yet written

    # --- the library's calls ------------------------------------------------------------------

    def start(self, profile: str, library: str) -> None:
        """The magic and the header (mcap-python's default ``library`` is its own version string:
        here it is always given)."""
        self._f.write(MAGIC + _record(HEADER, _string(profile) + _string(library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = len(self._schemas) + 1
        rec = _record(SCHEMA, _U16.pack(sid) + _string(name) + _string(encoding) + _U32.pack(len(data)) + bytes(data))
        self._schemas.append(rec)
        self._chunk.add(rec)
        self._maybe_finalize()
        return sid

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None) -> int:
        cid = len(self._channels) + 1
        rec = _record(CHANNEL, _U16.pack(cid) + _U16.pack(schema_id) + _string(topic) + _string(message_encoding)
                      + _string_map(metadata or {}))
        self._channels.append(rec)
        self._chunk.add(rec)
        self._maybe_finalize()
        return cid

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        self._stats(channel_id, 1, log_time, log_time)
        c = self._chunk
        c.times(log_time, log_time, 1)
        c.indexed(channel_id, [log_time], [c.count])
        c.add(bytes((MESSAGE,)) + _U64.pack(22 + len(data)) + _U16.pack(channel_id) + _U32.pack(sequence)
              + _U64.pack(log_time) + _U64.pack(publish_time) + bytes(data))
        self._maybe_finalize()

    def add_metadata(self, name: str, data: dict) -> None:
        self._write_pending()
        offset = self._f.tell()
        rec = _record(METADATA, _string(name) + _string_map(data))
        self._f.write(rec)
        self._metadata += 1
        self._metadata_indexes.append(_record(METADATA_INDEX, _U64.pack(offset) + _U64.pack(len(rec)) + _string(name)))

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        self._write_pending()
        offset = self._f.tell()
        body = (_U64.pack(log_time) + _U64.pack(create_time) + _string(name) + _string(media_type)
                + _U64.pack(len(data)) + bytes(data))
        rec = bytes((ATTACHMENT,)) + _U64.pack(len(body) + 4) + body + _U32.pack(zlib.crc32(body))
        self._f.write(rec)
        self._attachments += 1
        self._attachment_indexes.append(_record(ATTACHMENT_INDEX, _U64.pack(offset) + _U64.pack(len(rec))
                                                + _U64.pack(log_time) + _U64.pack(create_time) + _U64.pack(len(data))
                                                + _string(name) + _string(media_type)))

    def finish(self) -> None:
        """The last chunk, the data end, the summary (schemas, channels, statistics, chunk,
        attachment and metadata indexes, summary offsets), the footer and the closing magic."""
        self._finalize()
        self._write_pending()
        f = self._f
        f.write(_record(DATA_END, _U32.pack(0)))
        summary_start = f.tell()
        stats = (_U64.pack(self._messages) + _U16.pack(len(self._schemas)) + _U32.pack(len(self._channels))
                 + _U32.pack(self._attachments) + _U32.pack(self._metadata) + _U32.pack(self._chunks)
                 + _U64.pack(self._start_time) + _U64.pack(self._end_time) + _U32.pack(10 * len(self._counts))
                 + b"".join(_U16.pack(c) + _U64.pack(n) for c, n in self._counts.items()))
        groups = ((SCHEMA, self._schemas), (CHANNEL, self._channels), (STATISTICS, [_record(STATISTICS, stats)]),
                  (CHUNK_INDEX, self._chunk_indexes), (ATTACHMENT_INDEX, self._attachment_indexes),
                  (METADATA_INDEX, self._metadata_indexes))
        parts, offsets, pos = [], [], summary_start
        for opcode, recs in groups:
            data = b"".join(recs)
            parts.append(data)
            offsets.append(_record(SUMMARY_OFFSET, bytes((opcode,)) + _U64.pack(pos) + _U64.pack(len(data))))
            pos += len(data)
        summary_offset_start = pos
        summary = b"".join(parts + offsets)
        crc = zlib.crc32(struct.pack("<BQQQ", FOOTER, 20, summary_start if summary else 0, summary_offset_start),
                         zlib.crc32(summary))
        f.write(summary)
        f.write(_record(FOOTER, _U64.pack(summary_start if summary else 0) + _U64.pack(summary_offset_start)
                        + _U32.pack(crc)))
        f.write(MAGIC)

    # --- a block of messages ------------------------------------------------------------------

    def add_messages(self, channel_ids, log_times, datas, publish_times=None, sequences=None) -> None:
        """Messages in rows: row ``i`` is one message on each channel of ``channel_ids`` (K), in
        that order, each with log time ``log_times[i]`` (ns), publish time ``publish_times[i]``
        (default the log time) and sequence ``sequences[i]`` (default 0); the message on
        ``channel_ids[k]`` is row ``i`` of ``datas[k]``, an (n, L_k) uint8 matrix. The same file
        as ``add_message`` called for each row and channel in that order."""
        log = np.asarray(log_times, dtype=np.int64)
        n, K = len(log), len(channel_ids)
        if n == 0:
            return
        pub = log if publish_times is None else np.asarray(publish_times, dtype=np.int64)
        seq = np.zeros(n, dtype=np.int64) if sequences is None else np.asarray(sequences, dtype=np.int64)
        if log.min() < 0 or pub.min() < 0 or seq.min() < 0 or seq.max() >= 2**32:
            raise ValueError("add_messages: times must be >= 0 ns and sequences in [0, 2**32)")
        if len(datas) != K or len(set(channel_ids)) != K:
            raise ValueError(f"add_messages: expected one data matrix per channel and distinct channels, got "
                             f"{len(datas)} matrices for channels {list(channel_ids)}")
        for k, d in enumerate(datas):
            if d.ndim != 2 or d.shape[0] != n or d.dtype != np.uint8:
                raise ValueError(f"add_messages: datas[{k}] must be an ({n}, L) uint8 matrix, got {d.dtype} {d.shape}")
        sizes = [MESSAGE_HEAD + d.shape[1] for d in datas]
        G = sum(sizes)
        rows = np.empty((n, G), dtype=np.uint8)
        ends = np.cumsum(sizes)                          # each message's end within its row
        for k, (cid, d) in enumerate(zip(channel_ids, datas)):
            o = int(ends[k]) - sizes[k]
            rows[:, o] = MESSAGE
            rows[:, o + 1:o + 9] = np.frombuffer(_U64.pack(sizes[k] - 9), dtype=np.uint8)
            rows[:, o + 9:o + 11] = np.frombuffer(_U16.pack(cid), dtype=np.uint8)
            rows[:, o + 11:o + 15] = seq.astype("<u4").view(np.uint8).reshape(n, 4)
            rows[:, o + 15:o + 23] = log.astype("<u8").view(np.uint8).reshape(n, 8)
            rows[:, o + 23:o + 31] = pub.astype("<u8").view(np.uint8).reshape(n, 8)
            rows[:, o + 31:o + sizes[k]] = d
        flat = rows.reshape(-1)
        # message m (row m // K, channel m % K) ends at byte msg_end[m] of the block
        msg_end = (np.arange(n, dtype=np.int64)[:, None] * G + ends[None, :]).ravel()
        first = 0                                        # the block's first message not yet in a chunk
        while first < n * K:
            c = self._chunk
            base = 0 if first == 0 else int(msg_end[first - 1])     # its start in the block
            # the library closes the chunk after the first message that takes it over chunk_size
            over = max(first, int(np.searchsorted(msg_end, self._chunk_size - c.count + base, side="right")))
            last = min(over, n * K - 1)                  # the chunk's last message of this block
            self._take(first, last + 1, base, msg_end, flat, channel_ids, log, K)
            first = last + 1
            if over < n * K:
                self._finalize()

    def _take(self, m0: int, m1: int, base: int, msg_end, flat, channel_ids, log, K: int) -> None:
        """Messages ``m0 .. m1 - 1`` of a block into the open chunk (bytes ``base`` .. the
        end of message ``m1 - 1`` of ``flat``)."""
        c = self._chunk
        end = int(msg_end[m1 - 1])
        starts = np.empty(m1 - m0, dtype=np.int64)      # each message's offset in the chunk
        starts[0] = c.count
        starts[1:] = c.count + msg_end[m0:m1 - 1] - base
        rows = np.arange(m0, m1) // K
        lt = log[rows]
        lo, hi = int(lt.min()), int(lt.max())
        c.times(lo, hi, m1 - m0)
        for j in range(min(K, m1 - m0)):                 # channels in the order of their first message
            cid = channel_ids[(m0 + j) % K]
            self._stats(cid, len(range(j, m1 - m0, K)), lo, hi)
            c.indexed(cid, lt[j::K], starts[j::K])
        c.add(flat[base:end].tobytes())

    # --- bookkeeping --------------------------------------------------------------------------

    def _stats(self, channel_id: int, n: int, lo: int, hi: int) -> None:
        """``n`` messages on ``channel_id`` with log times in ``[lo, hi]`` (the statistics)."""
        self._times(lo, hi)
        self._counts[channel_id] = self._counts.get(channel_id, 0) + n
        self._messages += n

    def _times(self, lo: int, hi: int) -> None:
        self._start_time = lo if self._messages == 0 else min(self._start_time, lo)
        self._end_time = max(self._end_time, hi)

    def _maybe_finalize(self) -> None:
        if self._chunk.count > self._chunk_size:
            self._finalize()

    def _finalize(self) -> None:
        """Close the open chunk (if it holds a message): its records are compressed on a thread
        (:class:`_Compression`) while the next chunk is laid out, and written, with its message
        indexes and its chunk index for the summary, before the next chunk or any other record
        (:meth:`_write_pending`): the same bytes in the same order."""
        c = self._chunk
        if c.messages == 0:
            return
        self._chunks += 1
        data = b"".join(c.pieces)
        job = _Compression(data)
        self._write_pending()
        self._pending = (c, data, job)
        self._chunk = _Chunk()

    def _write_pending(self) -> None:
        """Write the closed chunk whose compression runs (:meth:`_finalize`), if any."""
        if self._pending is None:
            return
        c, data, job = self._pending
        self._pending = None
        compressed = job.result()
        f = self._f
        chunk_start = f.tell()
        rec = _record(CHUNK, _U64.pack(c.start_time) + _U64.pack(c.end_time) + _U64.pack(len(data))
                      + _U32.pack(zlib.crc32(data)) + _string("zstd") + _U64.pack(len(compressed)) + compressed)
        f.write(rec)
        index_start = f.tell()
        offsets, pieces, pos = [], [], 0
        for cid, (ts, offs) in c.index.items():
            pairs = np.empty((sum(len(t) for t in ts), 2), dtype="<u8")
            pairs[:, 0] = np.concatenate([np.asarray(t, dtype=np.int64) for t in ts])
            pairs[:, 1] = np.concatenate([np.asarray(o, dtype=np.int64) for o in offs])
            r = _record(MESSAGE_INDEX, _U16.pack(cid) + _U32.pack(16 * len(pairs)) + pairs.tobytes())
            offsets.append(_U16.pack(cid) + _U64.pack(index_start + pos))
            pieces.append(r)
            pos += len(r)
        f.write(b"".join(pieces))
        self._chunk_indexes.append(_record(CHUNK_INDEX, _U64.pack(c.start_time) + _U64.pack(c.end_time)
                                           + _U64.pack(chunk_start) + _U64.pack(len(rec))
                                           + _U32.pack(10 * len(offsets)) + b"".join(offsets) + _U64.pack(pos)
                                           + _string("zstd") + _U64.pack(len(compressed)) + _U64.pack(len(data))))


class _Compression:
    """:func:`_zstd_compress` of one chunk's records on a thread of its own: zstandard releases
    the GIL while it compresses (measured here: two threads compress 1 MiB chunks in 0.55x the
    time of one), so the next chunk's messages are rendered and laid out meanwhile, on the other
    core. :meth:`result` waits for it (and raises what it raised)."""

    def __init__(self, data: bytes) -> None:
        self._out: bytes | None = None
        self._err: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(data,), name="mcap-zstd", daemon=True)
        self._thread.start()

    def _run(self, data: bytes) -> None:
        try:
            self._out = _zstd_compress(data)
        except BaseException as exc:        # handed to the writer's thread by result()
            self._err = exc

    def result(self) -> bytes:
        self._thread.join()
        if self._err is not None:
            raise self._err
        assert self._out is not None
        return self._out


def _zstd_compress(data: bytes) -> bytes:
    """zstd as mcap-python compresses a chunk: ``zstandard.compress`` at its default level."""
    import zstandard
    return zstandard.compress(data)


class LibraryWriter:
    """:class:`BatchWriter`'s methods on mcap-python's own ``Writer(f, compression=ZSTD)``, a
    message at a time (:meth:`add_messages` loops over the rows): the reference path, the same
    bytes (the tests hold the two to each other)."""

    def __init__(self, f, chunk_size: int = CHUNK_SIZE) -> None:
        from mcap.writer import CompressionType, Writer
        self._w = Writer(f, chunk_size=chunk_size, compression=CompressionType.ZSTD)

    def start(self, profile: str, library: str) -> None:
        self._w.start(profile=profile, library=library)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        return self._w.register_schema(name=name, encoding=encoding, data=data)

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict | None = None) -> int:
        return self._w.register_channel(topic=topic, message_encoding=message_encoding, schema_id=schema_id,
                                        metadata=metadata or {})

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0) -> None:
        self._w.add_message(channel_id, log_time=log_time, data=data, publish_time=publish_time, sequence=sequence)

    def add_metadata(self, name: str, data: dict) -> None:
        self._w.add_metadata(name, data)

    def add_attachment(self, create_time: int, log_time: int, name: str, media_type: str, data: bytes) -> None:
        self._w.add_attachment(create_time=create_time, log_time=log_time, name=name, media_type=media_type, data=data)

    def finish(self) -> None:
        self._w.finish()

    def add_messages(self, channel_ids, log_times, datas, publish_times=None, sequences=None) -> None:
        log = [int(x) for x in log_times]
        pub = log if publish_times is None else [int(x) for x in publish_times]
        seq = [0] * len(log) if sequences is None else [int(x) for x in sequences]
        blobs = [(cid, d.tobytes(), d.shape[1]) for cid, d in zip(channel_ids, datas)]
        add = self._w.add_message
        for i in range(len(log)):
            for cid, data, L in blobs:
                add(cid, log[i], data[i * L:(i + 1) * L], pub[i], seq[i])
