"""Setpoint streaming to ctraccd, version 1 of the wire format (docs/STREAMING.md).

Standard library only. The encoders and decoders produce and accept exactly the bytes of the C++
reference (include/ctracc/client/stream_protocol.hpp, src/client/stream_protocol.cpp), and the
decoders refuse the same malformed datagrams with the same messages, so that a refusal reads the
same whichever side reports it.
"""

from __future__ import annotations

import socket
import struct
import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

__all__ = [
    "Setpoint", "State", "ProtocolError", "StreamError", "StreamRefused", "StreamTimeout",
    "StreamClosed", "encode_setpoint", "decode_setpoint", "encode_state", "decode_state",
    "StreamClient", "STATUSES", "ARM_STATES",
]

# docs/STREAMING.md, "Byte layout, version 1": the constants of stream_protocol.hpp.
SETPOINT_MAGIC = 0x50535443  # the bytes "CTSP"
STATE_MAGIC = 0x54535443  # the bytes "CTST"
VERSION = 1
KIND_SETPOINT = 1
KIND_END = 2
HAS_VELOCITY = 0x1
HAS_ACCELERATION = 0x2
MAX_JOINTS = 64
MAX_REASON_BYTES = 240
SETPOINT_HEADER = struct.Struct("<IHHQqHHI")  # 32 bytes
STATE_HEADER = struct.Struct("<IHBBQQdHhHH")  # 40 bytes
RECV_BYTES = 65536  # far more than the largest message (40 + 32*64 + 240 bytes)

# The numbers of the status and daemon-state fields, in order (docs/STREAMING.md, "State").
STATUSES = ("active", "refused", "waiting")
ARM_STATES = ("disabled", "holding", "moving", "tracking", "stopping", "disabling", "faulted",
              "stopped", "streaming", "teach")


class ProtocolError(ValueError):
    """A datagram that is not a valid version-1 message; the text says what is wrong."""


class StreamError(Exception):
    """Base of the errors of StreamClient."""


class StreamRefused(StreamError):
    """The daemon refused the connection in its first message (e.g. another client streams)."""

    def __init__(self, reason: str, state: Optional["State"] = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.state = state


class StreamTimeout(StreamError, TimeoutError):
    """No state message arrived within the timeout."""


class StreamClosed(StreamError, ConnectionError):
    """The daemon closed the socket (docs/STREAMING.md: it does after a refused message)."""


@dataclass
class Setpoint:
    """One client message: a sample (end=False) or the end of the stream (end=True, no q)."""
    sequence: int
    client_time_ns: int
    q: list[float]
    dq: Optional[list[float]] = None
    ddq: Optional[list[float]] = None
    end: bool = False


@dataclass
class State:
    """One daemon message. status is one of STATUSES, state one of ARM_STATES. q, dq are the
    measured position and velocity, tau the applied torque, qd the reference the law tracks at
    that tick: a stream's first setpoint starts at qd (q differs from it by the tracking error)."""
    status: str
    state: str
    applied_sequence: int
    tick: int
    loop_time_s: float
    fault_cause: int = 0
    fault_joint: int = -1
    q: list[float] = field(default_factory=list)
    dq: list[float] = field(default_factory=list)
    tau: list[float] = field(default_factory=list)
    qd: list[float] = field(default_factory=list)
    reason: str = ""


def _doubles(values: Sequence[float]) -> bytes:
    return struct.pack(f"<{len(values)}d", *values)


def encode_setpoint(sp: Setpoint) -> bytes:
    """The datagram of sp. Raises ValueError for a setpoint that cannot be sent (the checks of
    the C++ encode: 1 to 64 joints, dq and ddq absent or of q's size). An empty dq or ddq counts
    as absent, as in C++. Values are sent as given: the daemon checks that they are finite."""
    if sp.end:
        # docs/STREAMING.md: an end message is the 32-byte header with n = 0 and no flags.
        n, flags, body = 0, 0, b""
    else:
        n = len(sp.q)
        if n == 0 or n > MAX_JOINTS:
            raise ValueError(f"a setpoint has {n} joints; 1 to {MAX_JOINTS} are allowed")
        flags = 0
        body = _doubles(sp.q)
        for name, values, bit in (("dq", sp.dq, HAS_VELOCITY), ("ddq", sp.ddq, HAS_ACCELERATION)):
            if values:
                if len(values) != n:
                    raise ValueError(f"{name} has {len(values)} values for {n} joints")
                flags |= bit
                body += _doubles(values)
    kind = KIND_END if sp.end else KIND_SETPOINT
    try:
        header = SETPOINT_HEADER.pack(SETPOINT_MAGIC, VERSION, kind, sp.sequence,
                                      sp.client_time_ns, n, flags, 0)
    except struct.error as e:
        raise ValueError(f"sequence {sp.sequence} or client time {sp.client_time_ns} does not "
                         f"fit its field (u64, i64): {e}") from None
    return header + body


def decode_setpoint(b: bytes) -> Setpoint:
    """The setpoint in one whole datagram; raises ProtocolError naming what is wrong, with the
    checks and in the order of the C++ decode (so the first problem found is the same one)."""
    b = bytes(b)
    if len(b) < SETPOINT_HEADER.size:
        raise ProtocolError(f"{len(b)} bytes: shorter than the 32-byte setpoint header")
    magic, version, kind, sequence, time_ns, n, flags, reserved = SETPOINT_HEADER.unpack_from(b)
    if magic != SETPOINT_MAGIC:
        raise ProtocolError(f"magic 0x{magic:08x} is not 0x{SETPOINT_MAGIC:08x} ('CTSP')")
    if version != VERSION:
        raise ProtocolError(f"version {version} is not {VERSION} "
                            "(the only version this daemon speaks)")
    if kind not in (KIND_SETPOINT, KIND_END):
        raise ProtocolError(f"kind {kind} is neither 1 (setpoint) nor 2 (end)")
    if flags & ~(HAS_VELOCITY | HAS_ACCELERATION):
        raise ProtocolError(f"flags 0x{flags:04x} set bits other than 0x1 (dq) and 0x2 (ddq)")
    if reserved != 0:
        raise ProtocolError("the reserved field (bytes 28-31) is not 0")
    if kind == KIND_END:
        if n != 0 or flags != 0 or len(b) != SETPOINT_HEADER.size:
            raise ProtocolError(
                "an end message is the 32-byte header alone, with 0 joints and no flags")
        return Setpoint(sequence, time_ns, [], end=True)
    if n == 0 or n > MAX_JOINTS:
        raise ProtocolError(f"{n} joints; 1 to {MAX_JOINTS} are allowed")
    vectors = 1 + bool(flags & HAS_VELOCITY) + bool(flags & HAS_ACCELERATION)
    expected = SETPOINT_HEADER.size + 8 * n * vectors
    if len(b) != expected:
        raise ProtocolError(
            f"{len(b)} bytes for {n} joints with flags 0x{flags:x}: {expected} expected")
    values = list(struct.unpack_from(f"<{n * vectors}d", b, SETPOINT_HEADER.size))
    q, rest = values[:n], values[n:]
    dq = ddq = None
    if flags & HAS_VELOCITY:
        dq, rest = rest[:n], rest[n:]
    if flags & HAS_ACCELERATION:
        ddq = rest[:n]
    return Setpoint(sequence, time_ns, q, dq, ddq)


def encode_state(st: State) -> bytes:
    """The datagram of st (what the daemon sends; the tests' fake daemon uses it). A reason
    longer than 240 bytes is cut at a UTF-8 character boundary, as in C++."""
    n = len(st.q)
    if n > MAX_JOINTS or len(st.dq) != n or len(st.tau) != n or len(st.qd) != n:
        raise ValueError(f"a state message has q, dq, tau, qd of {n}, {len(st.dq)}, "
                         f"{len(st.tau)}, {len(st.qd)} values (equal, at most {MAX_JOINTS})")
    try:
        status, state = STATUSES.index(st.status), ARM_STATES.index(st.state)
    except ValueError:
        raise ValueError(f"status {st.status!r} or state {st.state!r} is not one of "
                         f"{STATUSES} / {ARM_STATES}") from None
    reason = st.reason.encode("utf-8")
    cut = min(len(reason), MAX_REASON_BYTES)
    while 0 < cut < len(reason) and (reason[cut] & 0xC0) == 0x80:
        cut -= 1  # a continuation byte: step back to the start of its character
    try:
        header = STATE_HEADER.pack(STATE_MAGIC, VERSION, status, state, st.applied_sequence,
                                   st.tick, st.loop_time_s, st.fault_cause, st.fault_joint, n, cut)
    except struct.error as e:
        raise ValueError(f"a state field does not fit its width: {e}") from None
    return (header + _doubles(st.q) + _doubles(st.dq) + _doubles(st.tau) + _doubles(st.qd)
            + reason[:cut])


def decode_state(b: bytes) -> State:
    """The state message in one whole datagram; raises ProtocolError naming what is wrong, with
    the checks and in the order of the C++ decode. Like C++, 0 joints is accepted here."""
    b = bytes(b)
    if len(b) < STATE_HEADER.size:
        raise ProtocolError(f"{len(b)} bytes: shorter than the 40-byte state header")
    (magic, version, status, state, applied, tick, loop_time, cause, joint, n,
     r) = STATE_HEADER.unpack_from(b)
    if magic != STATE_MAGIC:
        raise ProtocolError(f"magic 0x{magic:08x} is not 0x{STATE_MAGIC:08x} ('CTST')")
    if version != VERSION:
        raise ProtocolError(f"version {version} is not {VERSION}")
    if status >= len(STATUSES):
        raise ProtocolError(f"stream status {status} is not 0, 1 or 2")
    if state >= len(ARM_STATES):
        raise ProtocolError(f"arm state {state} is not 0 to 9")
    if n > MAX_JOINTS:
        raise ProtocolError(f"{n} joints; at most {MAX_JOINTS}")
    if r > MAX_REASON_BYTES:
        raise ProtocolError(f"a reason of {r} bytes; at most {MAX_REASON_BYTES}")
    expected = STATE_HEADER.size + 32 * n + r
    if len(b) != expected:
        raise ProtocolError(
            f"{len(b)} bytes for {n} joints and a {r}-byte reason: {expected} expected")
    values = list(struct.unpack_from(f"<{4 * n}d", b, STATE_HEADER.size))
    # C++ takes the reason's bytes as they are; never fail on them here either.
    reason = b[STATE_HEADER.size + 32 * n:].decode("utf-8", errors="replace")
    return State(STATUSES[status], ARM_STATES[state], applied, tick, loop_time, cause, joint,
                 values[:n], values[n:2 * n], values[2 * n:3 * n], values[3 * n:], reason)


class StreamClient:
    """One stream to ctraccd over its SOCK_SEQPACKET socket (docs/STREAMING.md, "The endpoint").

    Construction connects and takes the daemon's first message, kept as `initial_state`
    ('waiting', with the held reference qd to plan the first setpoint from). Every sent
    message gets one reply, in order; send() and receive() may be interleaved freely (a client
    may send ahead of the replies). A reply with status 'refused' is returned, not raised: the
    stream has ended (the reason says why) and the daemon closes the socket after it.
    """

    def __init__(self, path: str, timeout_s: float = 1.0) -> None:
        self.timeout_s = timeout_s
        self._sequence = 0
        self._last_time_ns: Optional[int] = None
        self._pending = 0  # messages sent whose reply is not received yet
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        try:
            self._sock.settimeout(timeout_s)
            self._sock.connect(path)
            self.initial_state = self.receive()
        except BaseException:
            self._sock.close()
            raise
        if self.initial_state.status == "refused":
            self._sock.close()
            raise StreamRefused(self.initial_state.reason, self.initial_state)

    def _send(self, sp: Setpoint) -> None:
        data = encode_setpoint(sp)
        try:
            # MSG_NOSIGNAL: a closed peer is an error here, not a SIGPIPE for the application.
            self._sock.settimeout(self.timeout_s)
            self._sock.send(data, socket.MSG_NOSIGNAL)
        except TimeoutError:
            raise StreamTimeout(f"could not send within {self.timeout_s} s") from None
        except (BrokenPipeError, ConnectionResetError) as e:
            raise StreamClosed(f"the daemon closed the stream ({e})") from None
        self._pending += 1

    def _next(self, client_time_ns: Optional[int]) -> tuple[int, int]:
        # docs/STREAMING.md: sequence and time stamp strictly increasing within a stream (the
        # daemon refuses anything else); the sequence starts at 1 since 0 means "none yet".
        # A time stamp given by the caller is sent as it is: the daemon judges it, and refuses
        # the stream naming the value. The clock's own is kept increasing past its resolution.
        t = time.monotonic_ns() if client_time_ns is None else int(client_time_ns)
        if client_time_ns is None and self._last_time_ns is not None and t <= self._last_time_ns:
            t = self._last_time_ns + 1
        self._sequence += 1
        self._last_time_ns = t
        return self._sequence, t

    def send(self, q: Sequence[float], dq: Optional[Sequence[float]] = None,
             ddq: Optional[Sequence[float]] = None, client_time_ns: Optional[int] = None) -> None:
        """Sends one sample with the next sequence number (1, 2, ...) and client_time_ns, or
        time.monotonic_ns() when not given. Its reply is for receive(). Raises ValueError for
        a sample that cannot be encoded, StreamClosed when the daemon has closed the socket."""
        sequence, t = self._next(client_time_ns)
        self._send(Setpoint(sequence, t, list(q), None if dq is None else list(dq),
                            None if ddq is None else list(ddq)))

    def receive(self, timeout_s: Optional[float] = None) -> State:
        """The next state message (the self.timeout_s default timeout when timeout_s is None).
        Returns a 'refused' message like any other: the caller decides what the end of the
        stream means to it. Raises StreamTimeout, StreamClosed on end of file, ProtocolError
        for a datagram that is not a state message."""
        timeout = self.timeout_s if timeout_s is None else timeout_s
        try:
            self._sock.settimeout(timeout)
            data = self._sock.recv(RECV_BYTES)
        except TimeoutError:
            raise StreamTimeout(f"no state message within {timeout} s") from None
        except ConnectionResetError as e:
            raise StreamClosed(f"the daemon closed the stream ({e})") from None
        if not data:  # a SEQPACKET end of file (messages are never empty)
            raise StreamClosed("the daemon closed the stream")
        self._pending = max(0, self._pending - 1)
        return decode_state(data)

    def receive_ready(self) -> Optional[State]:
        """A state message that has already arrived, without waiting; None when none has. For
        a client that sends ahead of the replies and takes them as they come (a client that
        waits for each reply at the loop's rate waits a tick each time and falls behind its own
        clock). Raises as receive() does."""
        try:
            self._sock.settimeout(0.0)  # non-blocking
            data = self._sock.recv(RECV_BYTES)
        except (BlockingIOError, TimeoutError):
            return None
        except ConnectionResetError as e:
            raise StreamClosed(f"the daemon closed the stream ({e})") from None
        if not data:
            raise StreamClosed("the daemon closed the stream")
        self._pending = max(0, self._pending - 1)
        return decode_state(data)

    @property
    def pending(self) -> int:
        """Messages sent whose reply has not been received yet."""
        return self._pending

    def exchange(self, q: Sequence[float], dq: Optional[Sequence[float]] = None,
                 ddq: Optional[Sequence[float]] = None) -> State:
        """send() then receive(): the reply to this sample when none other is pending. A
        'refused' reply is returned, not raised."""
        self.send(q, dq, ddq)
        return self.receive()

    def end(self) -> State:
        """Sends the end message (kind 2; docs/STREAMING.md: the arm decelerates to hold) and
        returns its reply, normally 'refused' with "the client ended the stream". Replies still
        pending for earlier samples are read and dropped first; a 'refused' one among them is
        returned instead (the stream had already ended)."""
        try:
            self._send(Setpoint(*self._next(None), [], end=True))
        except StreamClosed:
            self._pending = 0  # the daemon had closed: its last words may still be readable
            while True:  # ends with the 'refused' message, or StreamClosed when there is none
                if (reply := self.receive()).status == "refused":
                    return reply
        while True:
            reply = self.receive()
            if reply.status == "refused" or self._pending == 0:
                return reply

    def close(self) -> None:
        """Closes the socket; the daemon ends the stream as for an end message."""
        self._sock.close()

    def fileno(self) -> int:
        return self._sock.fileno()

    def __enter__(self) -> "StreamClient":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
