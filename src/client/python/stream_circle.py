"""Streams a circle of joints 0 and 1 to ctraccd (docs/STREAMING.md, "Clients": the example of
the Python client).

    python3 stream_circle.py --socket /run/ctracc/ctracc.sock.stream [--rate-hz 100]
        [--duration-s 5] [--radius-rad 0.2] [--period-s 4] [--lock-step]

It sends ahead: each sample at its deadline, the replies taken as they come, never waited for
(a client that waits for each reply at the loop's rate waits up to a tick each time and falls
behind its clock). --lock-step waits for each reply instead.

The arm must be holding (`ctraccctl enable`). The motion starts at the held reference c = qd of
the daemon's first ('waiting') message, not at the measured q, which differs from it by the
holding error:

    q0 = c0 + r s(t) (1 - cos wt),   q1 = c1 + r s(t) sin wt,   w = 2 pi / period,

with s a quintic smoothstep from 0 to 1 over the first period (s, s' and s'' are 0 at t = 0), so
the first sample is the held reference itself, exactly, and the velocity and acceleration start
at 0: the daemon takes the first sample within streaming.start_tolerance_rad of qd, and no later
sample asks for a velocity step. The other joints stay where they are.

Prints one summary line. Exit status: 0 the stream ran to its end; 1 it was refused, or
failed (could not connect, timed out, closed); 2 usage error.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Optional, Sequence

from ctracc_stream import ProtocolError, StreamClient, StreamError, StreamRefused


def envelope(t: float, period: float) -> tuple[float, float]:
    """The quintic smoothstep 10u^3 - 15u^4 + 6u^5 of u = t/period clipped to [0, 1], and its
    time derivative."""
    u = min(max(t / period, 0.0), 1.0)
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / period
    return s, ds


def circle(t: float, centre: Sequence[float], radius: float,
           period: float) -> tuple[list[float], list[float]]:
    """Position and analytic velocity of every joint at t seconds from the start."""
    w = 2.0 * math.pi / period
    s, ds = envelope(t, period)
    c, sn = math.cos(w * t), math.sin(w * t)
    q, dq = list(centre), [0.0] * len(centre)
    q[0] = centre[0] + radius * s * (1.0 - c)
    q[1] = centre[1] + radius * s * sn
    dq[0] = radius * (ds * (1.0 - c) + s * w * sn)
    dq[1] = radius * (ds * sn + s * w * c)
    return q, dq


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--socket", required=True, help="the daemon's streaming socket")
    parser.add_argument("--rate-hz", type=float, default=100.0)
    parser.add_argument("--duration-s", type=float, default=5.0)
    parser.add_argument("--radius-rad", type=float, default=0.2)
    parser.add_argument("--period-s", type=float, default=4.0)
    parser.add_argument("--lock-step", action="store_true",
                        help="wait for each reply before the next sample (by default it sends "
                             "ahead and takes the replies as they come)")
    args = parser.parse_args(argv)  # exits with status 2 on a usage error
    for name in ("rate_hz", "duration_s", "period_s"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            parser.error(f"--{name.replace('_', '-')} must be positive, not {value}")
    if not math.isfinite(args.radius_rad):
        parser.error(f"--radius-rad must be finite, not {args.radius_rad}")
    return args


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    sent_count, skipped_count, max_err = 0, 0, []
    refusal: Optional[str] = None

    def summary() -> None:
        errors = " ".join(f"{e:.6f}" for e in max_err) or "-"
        # sent + skipped is the number of deadlines passed, so a reader can tell a late client
        # (skipped deadlines) from a lost sample.
        print(f"stream_circle: {sent_count} samples sent, refusals: {refusal or 0}, "
              f"max |q_measured - q_sent| per joint (rad): {errors}, "
              f"deadlines skipped (late): {skipped_count}", flush=True)

    try:
        client = StreamClient(args.socket)
    except StreamRefused as e:
        refusal = e.reason or "refused (no reason given)"
        summary()
        return 1
    except (OSError, StreamError, ProtocolError) as e:
        print(f"stream_circle: cannot stream to {args.socket}: {e}", file=sys.stderr)
        return 1
    with client:
        # docs/STREAMING.md: the first setpoint starts at the reference the law holds, q_d.
        centre = list(client.initial_state.qd)
        if len(centre) < 2:
            print(f"stream_circle: the arm has {len(centre)} joint(s); the circle needs 2",
                  file=sys.stderr)
            return 1
        max_err = [0.0] * len(centre)
        period_ns = round(1e9 / args.rate_hz)
        samples = math.floor(args.duration_s * args.rate_hz + 1e-9) + 1  # t = 0 .. duration
        sent: dict[int, list[float]] = {}  # sequence -> q, until its reply arrives

        def take(reply) -> bool:
            """One reply: False when it ends the stream (refused)."""
            nonlocal refusal
            if reply.status == "refused":
                refusal = reply.reason or "refused (no reason given)"
                return False
            q_sent = sent.get(reply.applied_sequence)
            if q_sent is not None:
                for j, (measured, wanted) in enumerate(zip(reply.q, q_sent)):
                    max_err[j] = max(max_err[j], abs(measured - wanted))
            for seq in [s for s in sent if s <= reply.applied_sequence]:
                del sent[seq]
            return True

        start_ns = time.monotonic_ns()
        k = 0
        try:
            while k < samples:
                # Absolute deadlines start + k period: a late wake-up does not shift the rest.
                deadline = start_ns + k * period_ns
                now = time.monotonic_ns()
                if now < deadline:
                    time.sleep((deadline - now) / 1e9)
                elif now - deadline > period_ns and k > 0:
                    # More than a period late: skip to the next deadline rather than send a
                    # burst of stale samples; the daemon interpolates over the longer h.
                    next_k = -(-(now - start_ns) // period_ns)
                    skipped_count += min(next_k, samples) - k
                    k = next_k
                    continue
                q, dq = circle((deadline - start_ns) / 1e9, centre, args.radius_rad,
                               args.period_s)
                # The stamp is the deadline, the instant q is the motion's: h is then the
                # schedule's, not the send's jitter (docs/STREAMING.md: h = t_k - t_(k-1)).
                client.send(q, dq, client_time_ns=deadline)
                sent_count += 1
                sent[sent_count] = q  # the client numbers samples 1, 2, ...
                if args.lock_step:
                    if not take(client.receive()):
                        break
                else:
                    # Send ahead: take the replies that have come, never wait for one.
                    ended = False
                    while (reply := client.receive_ready()) is not None:
                        if not take(reply):
                            ended = True
                            break
                    if ended:
                        break
                k += 1
            else:
                # The replies still on their way, then the end message: it ends the stream,
                # and its 'refused' reply ("the client ended the stream") is the normal end,
                # not a refusal (docs/STREAMING.md).
                while client.pending > 0 and refusal is None:
                    take(client.receive())
                if refusal is None:
                    client.end()
        except (StreamError, ProtocolError) as e:
            print(f"stream_circle: the stream failed: {e}", file=sys.stderr)
            summary()
            return 1
    summary()
    return 0 if refusal is None else 1


if __name__ == "__main__":
    sys.exit(main())
