"""A viewer of the world node's live view, speaking the Foxglove WebSocket
protocol as Foxglove and Lichtblick do, for tests/dds/live_view.rs.

usage: foxglove_view.py URL SECONDS OUT_JSON

Connects to URL (ws://127.0.0.1:PORT) with subprotocol `foxglove.sdk.v1`
(the foxglove crate's server offers it; Lichtblick speaks it), reads the
server's serverInfo and advertised channels, subscribes to every channel and
for SECONDS decodes each message with its advertised schema: Foxglove's own
ROS 2 decoder (mcap-ros2-support, from the `ros2msg` schema text and CDR).
OUT_JSON: {"server": serverInfo, "channels": {topic: {encoding, schemaName,
schemaEncoding}}, "state": {tick: message}, "counts": {topic: n},
"times": n} with messages as plain values (fields by name, NaN as "nan").
"""
import asyncio
import json
import struct
import sys
import time
from pathlib import Path

import websockets
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from recording_check import plain  # beside this script: messages as plain values


async def view(url, seconds):
    got = {"server": None, "channels": {}, "state": {}, "counts": {}, "times": 0}
    decoders, topics = {}, {}
    async with websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        got["subprotocol"] = ws.subprotocol
        end = time.monotonic() + seconds
        next_id = 1
        while time.monotonic() < end:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(0.01, end - time.monotonic()))
            except asyncio.TimeoutError:
                break
            if isinstance(frame, str):
                op = json.loads(frame)
                if op["op"] == "serverInfo":
                    got["server"] = op
                elif op["op"] == "advertise":
                    subscriptions = []
                    for c in op["channels"]:
                        got["channels"][c["topic"]] = {k: c.get(k) for k in ("encoding", "schemaName", "schemaEncoding")}
                        schema = Schema(id=c["id"], name=c["schemaName"], encoding=c["schemaEncoding"],
                                        data=c["schema"].encode())
                        decoders[next_id] = DecoderFactory().decoder_for(c["encoding"], schema)
                        topics[next_id] = c["topic"]
                        subscriptions.append({"id": next_id, "channelId": c["id"]})
                        next_id += 1
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
                continue
            if frame[0] == 1:  # message data: subscription id, log time, payload
                sub, _log_time = struct.unpack_from("<IQ", frame, 1)
                topic = topics[sub]
                got["counts"][topic] = got["counts"].get(topic, 0) + 1
                msg = decoders[sub](frame[13:])
                if topic.endswith("/world/state"):
                    got["state"][str(msg.tick)] = plain(msg)
            elif frame[0] == 2:  # time
                got["times"] += 1
    return got


def main():
    url, seconds, out = sys.argv[1], float(sys.argv[2]), Path(sys.argv[3])
    out.write_text(json.dumps(asyncio.run(view(url, seconds))))


if __name__ == "__main__":
    main()
