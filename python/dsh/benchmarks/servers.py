"""``dsh bench servers``: the socket servers, measured in Rust (``dsh._core.bench_servers``).

* reading latency: a stand-in Pioneer sends SIPs to otos, which has N clients subscribed to
  encoders; latency runs from the SIP leaving the stand-in (one loopback hop before the server
  has it) to the encoder line parsed at each client; p50 and p99 over every (reading, client),
  beside one thread writing the same lines straight to N plain sockets;
* frames/s of 320x240 colour to one client asking frame after frame (1017 -> 1018 + 230,400
  bytes) from an unpaced camera (rate 0: how fast frames can go; ``dsh bench camera`` measures
  the pace), beside plain loopback TCP moving the same bytes per request, and streamed;
* resident memory per connected, subscribed client (two threads, a socket and an outbox each).

Targets from the issue: p99 under 5 ms with 64 clients; at least 30 frames/s.
"""

from __future__ import annotations

import argparse

from dsh import _core
from dsh.benchmarks._stats import header, row


def run(argv: list[str]) -> int:
    """Parses ``argv`` (``[--clients 64] [--readings 400] [--period 0.005] [--budget 2]
    [--memory-clients 256]``), runs the benchmark and prints its figures."""
    p = argparse.ArgumentParser(prog="dsh bench servers", description=__doc__)
    p.add_argument("--clients", type=int, default=64, help="encoder subscribers (64)")
    p.add_argument("--readings", type=int, default=400, help="SIPs sent (400)")
    p.add_argument("--period", type=float, default=0.005, help="seconds between SIPs (0.005)")
    p.add_argument("--budget", type=float, default=2.0, help="seconds per frame rate (2)")
    p.add_argument("--memory-clients", type=int, default=256, help="clients for memory (256)")
    args = p.parse_args(argv)
    if min(args.clients, args.readings, args.memory_clients) < 1:
        print("dsh bench servers: counts must be at least 1")
        return 2
    try:
        r = _core.bench_servers(
            clients=args.clients,
            readings=args.readings,
            period=args.period,
            budget=args.budget,
            memory_clients=args.memory_clients,
        )
    except (OSError, ValueError) as e:
        print(f"dsh bench servers: {e}")
        return 1
    header(f"otos reading latency, {r['clients']} subscribed clients", "plain fan-out")
    row("samples (readings x clients)", f"{r['samples']}")
    for q in ("p50", "p99"):
        ours, base = r[f"latency_{q}_us"], r[f"baseline_{q}_us"]
        row(q, f"{ours / 1000:.3f} ms", f"{base / 1000:.3f} ms", f"{ours / base:.2f}")
    row("max", f"{r['latency_max_us'] / 1000:.3f} ms")
    row("target p99", "< 5 ms")
    row("lines dropped (full outboxes)", f"{r['dropped']}")
    header(f"oculo frames, {r['frame_bytes']} bytes each", "plain TCP")
    oculo, tcp = r["oculo_fps"], r["tcp_request_fps"]
    row("frames/s, one request per frame", f"{oculo:.0f}", f"{tcp:.0f}", f"{oculo / tcp:.2f}")
    row("frames/s, plain TCP streamed (no requests)", "", f"{r['tcp_stream_fps']:.0f}")
    row("target", "30", "", "")
    header(f"memory, {r['memory_clients']} connected clients", "")
    row("resident bytes per client", f"{r['bytes_per_client'] / 1024:.1f} KiB")
    return 0
