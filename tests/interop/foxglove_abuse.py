"""Hostile and ordinary clients of the world's live view (the Foxglove
WebSocket server), for tests/dds/live_view.rs.

usage: foxglove_abuse.py MODE URL ARGS... OUT_JSON

- watch K SECONDS: K viewers at once (subprotocol foxglove.sdk.v1), each
  subscribing to every channel for SECONDS; records per viewer whether the
  server closed it, the messages and time messages it got, and the first and
  last tick of world/state it decoded (its tick is the state's first field).
- halfopen N SECONDS: opens N TCP connections that never start a handshake,
  holds them SECONDS, and records how many the server had closed by then.
- fragments N MB: N connections that finish the WebSocket handshake, then
  each sends MB megabytes of one binary message in 1 MiB fragments without
  its last one; records the megabytes each got out before the server closed
  it (or all of them).
- unknown N: one viewer subscribing to N channel ids no server advertised;
  records the status messages it got in 2 s and whether it was closed.

OUT_JSON gets the record.
"""
import asyncio
import base64
import json
import os
import socket
import struct
import sys
import time
from pathlib import Path
from urllib.parse import urlparse

import websockets


async def viewer(url, seconds):
    got = {"closed": False, "messages": 0, "times": 0, "ticks": []}
    try:
        async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
            end = time.monotonic() + seconds
            topics, next_id = {}, 1
            while time.monotonic() < end:
                try:
                    frame = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic()))
                except asyncio.TimeoutError:
                    break
                if isinstance(frame, str):
                    op = json.loads(frame)
                    if op["op"] == "advertise":
                        subs = []
                        for c in op["channels"]:
                            topics[next_id] = c["topic"]
                            subs.append({"id": next_id, "channelId": c["id"]})
                            next_id += 1
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                elif frame[0] == 1:
                    got["messages"] += 1
                    sub = struct.unpack_from("<I", frame, 1)[0]
                    if topics.get(sub, "").endswith("/world/state"):
                        # CDR: the 4-byte encapsulation header, then the uint64 tick.
                        got["ticks"].append(struct.unpack_from("<Q", frame, 13 + 4)[0])
                elif frame[0] == 2:
                    got["times"] += 1
    except websockets.exceptions.ConnectionClosed:
        got["closed"] = True
    got["ticks"] = got["ticks"][:1] + got["ticks"][-1:]
    return got


async def watch(url, k, seconds):
    return {"viewers": await asyncio.gather(*(viewer(url, seconds) for _ in range(k)))}


def halfopen(url, n, seconds):
    u = urlparse(url)
    socks = []
    for _ in range(n):
        s = socket.create_connection((u.hostname, u.port))
        s.setblocking(False)
        socks.append(s)
    time.sleep(seconds)
    closed = 0
    for s in socks:
        try:
            closed += s.recv(1) == b""
        except BlockingIOError:
            pass
        except OSError:
            closed += 1
        s.close()
    return {"opened": len(socks), "closed_by_server": closed}


def upgraded(url):
    u = urlparse(url)
    s = socket.create_connection((u.hostname, u.port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET / HTTP/1.1\r\nHost: {u.hostname}:{u.port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
               "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n").encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        reply += s.recv(4096)
    assert b" 101 " in reply.split(b"\r\n")[0], reply
    return s


def frame(opcode, fin, payload):
    mask = os.urandom(4)
    head = bytes([(0x80 if fin else 0) | opcode, 0x80 | 127]) + struct.pack(">Q", len(payload)) + mask
    # Binary fragments: the server reads no content, so only a head of it is masked.
    masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload[:64])) + payload[64:]
    return head + masked


def fragments(url, n, mb):
    conns = [upgraded(url) for _ in range(n)]
    chunk = b"x" * (1 << 20)
    sent = [0] * n
    for part in range(mb):
        for i, s in enumerate(conns):
            if s is None:
                continue
            try:
                s.sendall(frame(2 if part == 0 else 0, False, chunk))
                sent[i] += 1
            except OSError:
                conns[i] = None
    time.sleep(1.0)
    closed = 0
    for s in conns:
        if s is None:
            closed += 1
            continue
        s.setblocking(False)
        try:
            data = s.recv(1 << 16)
            closed += data == b"" or data[:1] == b"\x88"
        except BlockingIOError:
            pass
        except OSError:
            closed += 1
        s.close()
    return {"sent_mb": sent, "closed_by_server": closed}


async def unknown(url, n):
    got = {"statuses": 0, "closed": False}
    try:
        async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
            subs = [{"id": i + 1, "channelId": 1_000_000 + i} for i in range(n)]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            end = time.monotonic() + 2.0
            while time.monotonic() < end:
                try:
                    f = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic()))
                except asyncio.TimeoutError:
                    break
                if isinstance(f, str) and json.loads(f)["op"] == "status":
                    got["statuses"] += 1
    except websockets.exceptions.ConnectionClosed:
        got["closed"] = True
    return got


def main():
    mode, url, args, out = sys.argv[1], sys.argv[2], sys.argv[3:-1], Path(sys.argv[-1])
    if mode == "watch":
        record = asyncio.run(watch(url, int(args[0]), float(args[1])))
    elif mode == "halfopen":
        record = halfopen(url, int(args[0]), float(args[1]))
    elif mode == "fragments":
        record = fragments(url, int(args[0]), int(args[1]))
    elif mode == "unknown":
        record = asyncio.run(unknown(url, int(args[0])))
    else:
        raise SystemExit(f"unknown mode {mode}")
    out.write_text(json.dumps(record))


if __name__ == "__main__":
    main()
