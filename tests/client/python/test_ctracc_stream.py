"""Tests of the Python streaming client (src/client/python/ctracc_stream.py) and its example
(stream_circle.py): the literal bytes of docs/STREAMING.md, the decoders' refusals (the checks of
src/client/stream_protocol.cpp), and StreamClient against a fake daemon on a real SOCK_SEQPACKET
socket. Run: python3 -m unittest -v test_ctracc_stream (PYTHONPATH=src/client/python, or found
from this file's place in the tree)."""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import socket
import struct
import sys
import tempfile
import threading
import time
import unittest
from typing import Optional

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                                "src", "client", "python"))

import ctracc_stream as cs  # noqa: E402
import stream_circle  # noqa: E402

# docs/STREAMING.md, "Worked example (tested byte for byte)".
SETPOINT_EXAMPLE = bytes.fromhex("""
43 54 53 50  01 00  01 00  07 00 00 00 00 00 00 00  00 ca 9a 3b 00 00 00 00
02 00  00 00  00 00 00 00
00 00 00 00 00 00 e0 3f   00 00 00 00 00 00 d0 bf""")
STATE_EXAMPLE = bytes.fromhex("""
43 54 53 54  01 00  00  08  07 00 00 00 00 00 00 00  e8 03 00 00 00 00 00 00
00 00 00 00 00 00 f0 3f  00 00  ff ff  02 00  00 00
00 00 00 00 00 00 e0 3f   00 00 00 00 00 00 d0 bf
00 00 00 00 00 00 00 00   00 00 00 00 00 00 00 00
00 00 00 00 00 00 f8 3f   00 00 00 00 00 00 00 c0
00 00 00 00 00 00 e0 3f   00 00 00 00 00 00 d0 bf""")
ENDED = "the client ended the stream"
# The fake daemon's arm: measured q0 and the reference qd0 it holds (a holding error apart).
Q0 = (0.1, -0.2, 0.3)
QD0 = (0.1004, -0.2002, 0.2997)


class WorkedExamples(unittest.TestCase):
    def test_setpoint_example_encodes_and_decodes(self) -> None:
        sp = cs.Setpoint(7, 1_000_000_000, [0.5, -0.25])
        self.assertEqual(cs.encode_setpoint(sp), SETPOINT_EXAMPLE)
        self.assertEqual(cs.decode_setpoint(SETPOINT_EXAMPLE), sp)

    def test_state_example_encodes_and_decodes(self) -> None:
        st = cs.State("active", "streaming", 7, 1000, 1.0, 0, -1, [0.5, -0.25], [0.0, 0.0],
                      [1.5, -2.0], [0.5, -0.25], "")
        self.assertEqual(len(STATE_EXAMPLE), 40 + 32 * 2)
        self.assertEqual(cs.encode_state(st), STATE_EXAMPLE)
        self.assertEqual(cs.decode_state(STATE_EXAMPLE), st)


class RoundTrips(unittest.TestCase):
    def test_dq_and_ddq_at_64_joints(self) -> None:
        q = [0.01 * i for i in range(64)]
        dq = [-0.5 * i for i in range(64)]
        ddq = [1e-3 * i * i for i in range(64)]
        for sp, size in ((cs.Setpoint(1, -5, q, dq, ddq), 32 + 8 * 64 * 3),
                         (cs.Setpoint(2, 6, q, dq), 32 + 8 * 64 * 2),
                         (cs.Setpoint(3, 7, q, None, ddq), 32 + 8 * 64 * 2)):
            data = cs.encode_setpoint(sp)
            self.assertEqual(len(data), size)
            self.assertEqual(cs.decode_setpoint(data), sp)
        self.assertEqual(struct.unpack_from("<H", cs.encode_setpoint(sp), 26)[0], 0x2)

    def test_end_message_is_the_32_byte_header(self) -> None:
        # As in C++, an end message carries no joints whatever q holds.
        data = cs.encode_setpoint(cs.Setpoint(9, 42, [1.0, 2.0], [3.0, 4.0], end=True))
        self.assertEqual(data, struct.pack("<IHHQqHHI", 0x50535443, 1, 2, 9, 42, 0, 0, 0))
        self.assertEqual(len(data), 32)
        self.assertEqual(cs.decode_setpoint(data), cs.Setpoint(9, 42, [], end=True))

    def test_state_with_reason_and_64_joints(self) -> None:
        reason = "joint 5: velocity 3.2 rad/s beyond 2 rad/s"
        st = cs.State("refused", "stopping", 12, 99, 0.099, 3, 5, [1.0] * 64, [2.0] * 64,
                      [3.0] * 64, [0.01 * i - 0.3 for i in range(64)], reason)
        data = cs.encode_state(st)
        self.assertEqual(len(data), 40 + 32 * 64 + len(reason))
        # qd is the fourth vector, after q, dq, tau (docs/STREAMING.md, "State").
        self.assertEqual(list(struct.unpack_from("<64d", data, 40 + 24 * 64)), st.qd)
        self.assertEqual(cs.decode_state(data), st)

    def test_long_reason_is_cut_at_a_character_boundary(self) -> None:
        st = cs.State("refused", "holding", 0, 0, 0.0, reason="a" + "é" * 120)  # 241 bytes
        reason = cs.decode_state(cs.encode_state(st)).reason
        self.assertEqual(len(reason.encode()), 239)
        self.assertEqual(reason, "a" + "é" * 119)

    def test_state_without_joints_is_accepted_as_in_cpp(self) -> None:
        st = cs.State("refused", "holding", 0, 0, 0.0, reason="another client owns the stream")
        self.assertEqual(cs.decode_state(cs.encode_state(st)), st)

    def test_encoder_refuses_what_cannot_be_sent(self) -> None:
        with self.assertRaisesRegex(ValueError, "0 joints; 1 to 64"):
            cs.encode_setpoint(cs.Setpoint(1, 1, []))
        with self.assertRaisesRegex(ValueError, "65 joints; 1 to 64"):
            cs.encode_setpoint(cs.Setpoint(1, 1, [0.0] * 65))
        with self.assertRaisesRegex(ValueError, "dq has 1 values for 2 joints"):
            cs.encode_setpoint(cs.Setpoint(1, 1, [0.0, 0.0], [1.0]))
        with self.assertRaisesRegex(ValueError, "ddq has 3 values for 2 joints"):
            cs.encode_setpoint(cs.Setpoint(1, 1, [0.0, 0.0], None, [1.0] * 3))
        with self.assertRaisesRegex(ValueError, "does not fit"):
            cs.encode_setpoint(cs.Setpoint(-1, 1, [0.0]))

    def test_state_encoder_refuses_unequal_vectors(self) -> None:
        two = [0.0, 0.0]
        with self.assertRaisesRegex(ValueError, "q, dq, tau, qd of 2, 2, 2, 1 values"):
            cs.encode_state(cs.State("active", "streaming", 1, 1, 0.0, q=two, dq=two, tau=two,
                                     qd=[0.0]))
        with self.assertRaisesRegex(ValueError, "q, dq, tau, qd of 2, 2, 2, 0 values"):
            cs.encode_state(cs.State("active", "streaming", 1, 1, 0.0, q=two, dq=two, tau=two))
        with self.assertRaisesRegex(ValueError, "q, dq, tau, qd of 2, 2, 1, 2 values"):
            cs.encode_state(cs.State("active", "streaming", 1, 1, 0.0, q=two, dq=two, tau=[0.0],
                                     qd=two))


def patched(data: bytes, fmt: str, offset: int, *values: object) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, *values)
    return bytes(out)


class DecoderRefusals(unittest.TestCase):
    def refuses(self, decode, data: bytes, text: str) -> None:
        with self.assertRaises(cs.ProtocolError) as caught:
            decode(data)
        self.assertIn(text, str(caught.exception))
        self.assertIsInstance(caught.exception, ValueError)

    def test_setpoint(self) -> None:
        good = SETPOINT_EXAMPLE
        d = cs.decode_setpoint
        self.refuses(d, good[:31], "31 bytes: shorter than the 32-byte setpoint header")
        self.refuses(d, patched(good, "<I", 0, 0x12345678), "magic 0x12345678 is not 0x50535443")
        self.refuses(d, STATE_EXAMPLE, "magic 0x54535443 is not 0x50535443 ('CTSP')")
        self.refuses(d, patched(good, "<H", 4, 2), "version 2 is not 1")
        self.refuses(d, patched(good, "<H", 6, 3), "kind 3 is neither 1 (setpoint) nor 2 (end)")
        self.refuses(d, patched(good, "<H", 26, 0x5), "flags 0x0005 set bits other than")
        self.refuses(d, patched(good, "<I", 28, 1), "the reserved field (bytes 28-31) is not 0")
        self.refuses(d, patched(good, "<H", 24, 0), "0 joints; 1 to 64 are allowed")
        self.refuses(d, patched(good, "<H", 24, 65), "65 joints; 1 to 64 are allowed")
        self.refuses(d, good + bytes(8), "56 bytes for 2 joints with flags 0x0: 48 expected")
        self.refuses(d, patched(good, "<H", 26, 0x1), "48 bytes for 2 joints with flags 0x1: 64")
        end = cs.encode_setpoint(cs.Setpoint(1, 1, [], end=True))
        for bad in (patched(end, "<H", 24, 1), patched(end, "<H", 26, 1), end + bytes(8)):
            self.refuses(d, bad, "an end message is the 32-byte header alone")

    def test_state(self) -> None:
        good = STATE_EXAMPLE
        d = cs.decode_state
        self.refuses(d, good[:39], "39 bytes: shorter than the 40-byte state header")
        self.refuses(d, patched(good, "<I", 0, 0x50535443), "magic 0x50535443 is not 0x54535443")
        self.refuses(d, patched(good, "<H", 4, 0), "version 0 is not 1")
        self.refuses(d, patched(good, "<B", 6, 3), "stream status 3 is not 0, 1 or 2")
        self.refuses(d, patched(good, "<B", 7, 10), "arm state 10 is not 0 to 9")
        self.refuses(d, patched(good, "<H", 36, 65), "65 joints; at most 64")
        self.refuses(d, patched(good, "<H", 38, 241) + bytes(241),
                     "a reason of 241 bytes; at most 240")
        self.refuses(d, good[:-1], "103 bytes for 2 joints and a 0-byte reason: 104 expected")
        self.refuses(d, good[:-16], "88 bytes for 2 joints and a 0-byte reason: 104 expected")
        self.refuses(d, patched(good, "<H", 38, 4), "104 bytes for 2 joints and a 4-byte reason")


class FakeDaemon:
    """ctraccd's streaming socket, one connection: first message 'waiting' (or 'refused' when
    refuse_with is given), then per mode: 'echo' answers every setpoint 'active' with its
    sequence applied and q measured = qd = q sent, and the end message 'refused' (ENDED);
    'silent' answers nothing; 'eof' closes after the first message. The first message holds the
    reference qd0, off the measured q0 by a holding error as the daemon's would be."""

    def __init__(self, mode: str = "echo", q0: tuple[float, ...] = Q0,
                 qd0: tuple[float, ...] = QD0, refuse_with: Optional[str] = None) -> None:
        self.mode, self.q, self.qd, self.refuse_with = mode, list(q0), list(qd0), refuse_with
        self.received: list[cs.Setpoint] = []
        self.errors: list[str] = []
        self.tick = 0
        self._dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self._dir.name, "ctracc.sock.stream")
        self._listener = socket.socket(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        self._listener.bind(self.path)
        self._listener.listen(1)
        self._listener.settimeout(5.0)  # the thread ends even if no client comes
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _state(self, status: str, applied: int, reason: str = "") -> bytes:
        self.tick += 1
        n = len(self.q)
        return cs.encode_state(cs.State(status, "holding" if status == "waiting" else "streaming",
                                        applied, self.tick, self.tick * 1e-3, 0, -1, list(self.q),
                                        [0.0] * n, [0.0] * n, list(self.qd), reason))

    def _run(self) -> None:
        try:
            conn, _ = self._listener.accept()
        except OSError as e:
            self.errors.append(f"accept: {e}")
            return
        with conn:
            conn.settimeout(5.0)
            try:
                if self.refuse_with is not None:
                    conn.send(self._state("refused", 0, self.refuse_with))
                    return
                conn.send(self._state("waiting", 0))
                if self.mode == "eof":
                    return
                while data := conn.recv(65536):
                    sp = cs.decode_setpoint(data)
                    self.received.append(sp)
                    if self.mode == "silent":
                        continue
                    if sp.end:
                        conn.send(self._state("refused", self.received[-2].sequence
                                              if len(self.received) > 1 else 0, ENDED))
                        return
                    self.q, self.qd = list(sp.q), list(sp.q)
                    conn.send(self._state("active", sp.sequence))
            except (OSError, ValueError) as e:
                self.errors.append(f"{type(e).__name__}: {e}")

    def close(self) -> None:
        self._thread.join(5.0)
        self._listener.close()
        self._dir.cleanup()
        if self._thread.is_alive():
            raise AssertionError("the fake daemon's thread did not end")
        if self.errors:
            raise AssertionError(f"the fake daemon failed: {self.errors}")


class ClientAgainstFakeDaemon(unittest.TestCase):
    def daemon(self, **kwargs: object) -> FakeDaemon:
        d = FakeDaemon(**kwargs)  # type: ignore[arg-type]
        self.addCleanup(d.close)
        return d

    def test_sequences_and_times_increase_and_end_is_answered(self) -> None:
        d = self.daemon()
        with cs.StreamClient(d.path) as client:
            self.assertEqual(client.initial_state.status, "waiting")
            self.assertEqual(client.initial_state.q, list(Q0))
            self.assertEqual(client.initial_state.qd, list(QD0))
            for i in range(1, 11):
                reply = client.exchange([0.1 + 1e-3 * i, -0.2, 0.3], dq=[0.1, 0.0, 0.0])
                self.assertEqual((reply.status, reply.applied_sequence), ("active", i))
                self.assertEqual(reply.qd, [0.1 + 1e-3 * i, -0.2, 0.3])
            reply = client.end()
            self.assertEqual((reply.status, reply.reason), ("refused", ENDED))
        sequences = [sp.sequence for sp in d.received]
        self.assertEqual(sequences, list(range(1, 12)))
        times = [sp.client_time_ns for sp in d.received]
        self.assertTrue(all(b > a for a, b in zip(times, times[1:])), times)
        self.assertEqual(d.received[0].dq, [0.1, 0.0, 0.0])
        self.assertIsNone(d.received[0].ddq)
        self.assertTrue(d.received[-1].end)

    def test_end_reads_the_replies_still_pending(self) -> None:
        d = self.daemon()
        with cs.StreamClient(d.path) as client:
            for i in range(3):
                client.send([0.1, -0.2, 0.3 + 1e-3 * i], client_time_ns=1000 * (i + 1))
            reply = client.end()
            self.assertEqual((reply.status, reply.reason), ("refused", ENDED))
        self.assertEqual([sp.client_time_ns for sp in d.received[:3]], [1000, 2000, 3000])

    def test_receive_ready_takes_what_has_arrived_and_never_waits(self) -> None:
        d = self.daemon()
        with cs.StreamClient(d.path) as client:
            self.assertIsNone(client.receive_ready())  # nothing sent, nothing there
            for i in range(5):
                client.send([0.1, -0.2, 0.3 + 1e-3 * i], client_time_ns=1000 * (i + 1))
            self.assertEqual(client.pending, 5)
            applied = []
            deadline = time.monotonic() + 5.0
            while len(applied) < 5 and time.monotonic() < deadline:
                reply = client.receive_ready()
                if reply is not None:
                    applied.append(reply.applied_sequence)
            self.assertEqual(applied, [1, 2, 3, 4, 5])  # in order, one per sample
            self.assertEqual(client.pending, 0)
            started = time.monotonic()
            self.assertIsNone(client.receive_ready())
            self.assertLess(time.monotonic() - started, 0.05)  # returned at once
            reply = client.end()
            self.assertEqual((reply.status, reply.reason), ("refused", ENDED))

    def test_receive_timeout(self) -> None:
        d = self.daemon(mode="silent")
        with cs.StreamClient(d.path) as client:
            client.send([0.1, -0.2, 0.3])
            start = time.monotonic()
            with self.assertRaises(cs.StreamTimeout):
                client.receive(timeout_s=0.2)
            self.assertTrue(0.15 <= time.monotonic() - start <= 2.0, time.monotonic() - start)

    def test_refused_first_message_raises(self) -> None:
        d = self.daemon(refuse_with="another client owns the stream")
        with self.assertRaises(cs.StreamRefused) as caught:
            cs.StreamClient(d.path)
        self.assertEqual(caught.exception.reason, "another client owns the stream")
        self.assertEqual(caught.exception.state.status, "refused")

    def test_end_of_file_raises_closed(self) -> None:
        d = self.daemon(mode="eof")
        with cs.StreamClient(d.path) as client:
            with self.assertRaises(cs.StreamClosed):
                client.receive(timeout_s=2.0)
            with self.assertRaises(cs.StreamClosed):
                client.send([0.1, -0.2, 0.3])

    def test_no_daemon(self) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            with self.assertRaises(FileNotFoundError):
                cs.StreamClient(os.path.join(tmp, "none"))


class CircleExample(unittest.TestCase):
    def run_main(self, *argv: str) -> tuple[int, str]:
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            rc = stream_circle.main(list(argv))
        return rc, out.getvalue()

    def test_circle_against_the_fake_daemon(self) -> None:
        d = FakeDaemon()
        radius, period = 0.2, 0.2
        try:
            rc, out = self.run_main("--socket", d.path, "--rate-hz", "100", "--duration-s", "0.3",
                                    "--radius-rad", str(radius), "--period-s", str(period))
        finally:
            d.close()
        self.assertEqual(rc, 0, out)
        self.assertIn("samples sent, refusals: 0", out)
        self.assertTrue(d.received[-1].end)
        samples = d.received[:-1]
        self.assertTrue(20 <= len(samples) <= 40, len(samples))
        self.assertIn(f"stream_circle: {len(samples)} samples sent", out)
        # Every one of the 31 deadlines (t = 0 .. 0.3 s at 100 Hz) was sent or counted as skipped.
        skipped = re.search(r"deadlines skipped \(late\): (\d+)$", out.strip())
        self.assertIsNotNone(skipped, out)
        self.assertEqual(len(samples) + int(skipped.group(1)), 31, out)
        # The circle starts at the held reference qd, exactly, not at the measured q.
        self.assertEqual(samples[0].q, list(QD0))
        self.assertNotEqual(samples[0].q, list(Q0))
        self.assertEqual(samples[0].dq, [0.0, 0.0, 0.0])
        limit = radius * 2 * math.pi / period * 2
        for a, b in zip(samples, samples[1:]):
            h = (b.client_time_ns - a.client_time_ns) * 1e-9
            self.assertGreater(h, 0.0)
            for j in range(3):
                velocity = (b.q[j] - a.q[j]) / h
                self.assertLessEqual(abs(velocity), limit, (a, b))
                # The dq sent is the motion's derivative: the trapezoid rule over one interval.
                self.assertLess(abs(velocity - (a.dq[j] + b.dq[j]) / 2), 0.05 * limit, (a, b))
            self.assertEqual(b.q[2], QD0[2])

    def test_circle_lock_step_against_the_fake_daemon(self) -> None:
        d = FakeDaemon()
        try:
            rc, out = self.run_main("--socket", d.path, "--rate-hz", "100", "--duration-s", "0.2",
                                    "--lock-step")
        finally:
            d.close()
        self.assertEqual(rc, 0, out)
        self.assertIn("samples sent, refusals: 0", out)
        self.assertTrue(d.received[-1].end)
        self.assertTrue(10 <= len(d.received) - 1 <= 21, len(d.received))

    def test_refused_stream_exits_1(self) -> None:
        d = FakeDaemon(refuse_with="another client owns the stream")
        try:
            rc, out = self.run_main("--socket", d.path, "--duration-s", "0.1")
        finally:
            d.close()
        self.assertEqual(rc, 1)
        self.assertIn("refusals: another client owns the stream", out)

    def test_usage_error_exits_2(self) -> None:
        for argv in ([], ["--socket", "x", "--rate-hz", "0"], ["--socket", "x", "--bogus"]):
            with self.assertRaises(SystemExit) as caught:
                self.run_main(*argv)
            self.assertEqual(caught.exception.code, 2)


if __name__ == "__main__":
    unittest.main()
