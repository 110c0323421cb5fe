"""The whole records of an MCAP file read in file order, for a ROS 2 ``.mcap`` bag cut short.

An MCAP file that was not closed (a recording killed, a partial download) has no footer and no
summary, and rosbags refuses it ("File end magic is invalid"). Its data section is still a plain
sequence of records, each ``opcode (u8) | length (u64 LE) | content``, with schemas, channels and
messages either at the top level or inside chunks (``start u64 | end u64 | size u64 | crc u32 |
compression str | records (u64-prefixed)``). This module reads that sequence up to the first record
that is cut or does not decompress, and says where it stopped.

Only what pfslam needs is decoded: schemas (name, encoding, text), channels (topic, schema) and
messages (channel, log time, CDR bytes). Everything else (indexes, attachments, metadata) is skipped.
Record layouts follow the MCAP specification (https://mcap.dev/spec).
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

from ..errors import InputError

MAGIC = b"\x89MCAP0\r\n"

_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 0x03, 0x04, 0x05, 0x06


class _Format:
    def __init__(self, name: str) -> None:
        self.name = name


class _Msgdef:
    """A schema's text and format, shaped like rosbags' (``format.name == "MSG"`` for ``.msg`` text)."""

    def __init__(self, data: str, encoding: str) -> None:
        self.data = data
        self.format = _Format("MSG" if encoding == "ros2msg" else encoding.upper())


class McapConnection:
    """One channel of a cut MCAP file, shaped like a rosbags connection (``topic``, ``msgtype``, ``msgdef``)."""

    def __init__(self, cid: int, topic: str, msgtype: str, msgdef: str, encoding: str) -> None:
        self.id, self.topic, self.msgtype, self.msgdef, self.msgcount = cid, topic, msgtype, _Msgdef(msgdef, encoding), 0


def _string(buf: bytes | memoryview, pos: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, pos)
    end = pos + 4 + n
    if end > len(buf):
        raise ValueError("string runs past its record")
    return bytes(buf[pos + 4 : end]).decode(), end


def _records(buf: bytes | memoryview, pos: int) -> Any:
    """``(start, opcode, content)`` of each whole record from ``pos``; stops before a cut one."""
    while pos + 9 <= len(buf):
        op = buf[pos]
        (n,) = struct.unpack_from("<Q", buf, pos + 1)
        if pos + 9 + n > len(buf):
            return
        yield pos, op, memoryview(buf)[pos + 9 : pos + 9 + n]
        pos += 9 + n


def _decompress(compression: str, data: memoryview, size: int) -> bytes | memoryview:
    if compression == "":
        return data
    if compression == "zstd":
        from backports import zstd  # what rosbags itself uses for zstd (Python < 3.14)

        return bytes(zstd.decompress(bytes(data)))
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(bytes(data)))
    raise ValueError(f"unknown chunk compression {compression!r}")


class McapRecords:
    """Connections and messages of the whole records of an MCAP file (rosbags' reader interface).

    Parameters
    ----------
    path
        An ``.mcap`` file, typically one whose end is missing.

    Attributes
    ----------
    connections : list of McapConnection
        The channels whose schema and channel records were read.
    stopped_at : str or None
        Where the whole records end, or ``None`` when the file ends on a whole record.

    Raises
    ------
    InputError
        The file is not MCAP, or no whole channel record is left.
    """

    def __init__(self, path: Path) -> None:
        data = path.read_bytes()
        if not data.startswith(MAGIC):
            raise InputError(f"{path}: not an MCAP file (no MCAP magic)")
        self._schemas: dict[int, tuple[str, str, str]] = {}
        self._by_id: dict[int, McapConnection] = {}
        self._msgs: list[tuple[int, int, bytes]] = []
        self.stopped_at: str | None = None
        end = len(MAGIC)
        for pos, op, content in _records(data, len(MAGIC)):
            try:
                if op == _CHUNK:
                    _start, _end, size, _crc = struct.unpack_from("<QQQI", content, 0)
                    compression, q = _string(content, 28)
                    (n,) = struct.unpack_from("<Q", content, q)
                    inner = _decompress(compression, content[q + 8 : q + 8 + n], size)
                    for _p, iop, icontent in _records(inner, 0):
                        self._record(iop, icontent)
                else:
                    self._record(op, content)
            except (struct.error, ValueError, RuntimeError, OSError, UnicodeDecodeError) as e:
                self.stopped_at = f"byte {pos} of {len(data)} (a corrupt record: {type(e).__name__}: {e})"
                break
            end = pos + 9 + len(content)
        if self.stopped_at is None and end < len(data) and not data.endswith(MAGIC):
            self.stopped_at = f"byte {end} of {len(data)} (the last {len(data) - end} bytes are a cut record)"
        if not self._by_id:
            raise InputError(f"{path}: cannot read the ROS 2 bag (truncated or corrupt?): no whole channel record")

    def _record(self, op: int, c: memoryview) -> None:
        if op == _SCHEMA:
            (sid,) = struct.unpack_from("<H", c, 0)
            name, q = _string(c, 2)
            encoding, q = _string(c, q)
            (n,) = struct.unpack_from("<I", c, q)
            self._schemas[sid] = (name, encoding, bytes(c[q + 4 : q + 4 + n]).decode())
        elif op == _CHANNEL:
            cid, sid = struct.unpack_from("<HH", c, 0)
            topic, q = _string(c, 4)
            if cid not in self._by_id and sid in self._schemas:
                name, encoding, text = self._schemas[sid]
                self._by_id[cid] = McapConnection(cid, topic, name, text, encoding)
        elif op == _MESSAGE:
            cid, _seq, log_time, _pub = struct.unpack_from("<HIQQ", c, 0)
            self._msgs.append((cid, log_time, bytes(c[22:])))
            if cid in self._by_id:
                self._by_id[cid].msgcount += 1

    @property
    def connections(self) -> list[McapConnection]:
        return list(self._by_id.values())

    def messages(self, connections: list[Any]) -> Any:
        """``(connection, log time in ns, CDR bytes)`` of each message on ``connections``, in file order."""
        ids = {c.id for c in connections}
        for cid, t, raw in self._msgs:
            if cid in ids:
                yield self._by_id[cid], t, raw
