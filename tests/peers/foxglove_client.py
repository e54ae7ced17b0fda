"""A Foxglove WebSocket client for `imp run --live` and `imp view`, written from the protocol
(JSON text ops and binary opcodes), with `websockets` and the `mcap-ros2-support` CDR decoder.

Input (JSON on stdin):
  {"url": "ws://127.0.0.1:PORT", "mode": MODE, "topics": [TOPIC...], "timeout": S,
   "subprotocol": "foxglove.websocket.v1" (default) | "foxglove.sdk.v1", "asset": bool,
   "all": bool, "later": [TOPIC...], "later_after_s": S, "decode": bool (default true)}
Modes:
  subscribe: connects (retrying until the server is up), subscribes to `topics` (every
             channel with "all": true) as they are advertised, decodes every message (only counts them with "decode": false) until the server closes or `timeout`; with
             "asset", fetches the first `package://` mesh of /robot_description.
  stall:     connects, subscribes to every channel, prints {"subscribed": N}, then stops
             reading for `timeout` seconds.
  garbage:   sends a non-HTTP request on one connection, and invalid frames on a WebSocket one.
Output (JSON on stdout):
  subprotocol, server_info, advertised topics, counts per topic,
  joint_states: [[t_ns, stamp_ns, [q...]], ...], phases: [[t_ns, text], ...],
  probes: {topic: [[t_ns, value], ...]}, tf_static_frames, robot_description_len,
  asset: {uri, status, size, error}; status: [[level, message], ...] the server sent;
  garbage: what the server did with each bad client.
"""

import asyncio
import json
import re
import socket
import struct
import sys
import time
from types import SimpleNamespace
from urllib.parse import urlparse

import websockets
from mcap_ros2.decoder import DecoderFactory

LEGACY = "foxglove.websocket.v1"


async def connect(url, subprotocol, timeout):
    """Connects, retrying while the server is not up yet."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return await websockets.connect(
                url, subprotocols=[subprotocol], max_size=None, open_timeout=5
            )
        except (OSError, websockets.exceptions.InvalidHandshake):
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.02)


def decoder(channel):
    schema = SimpleNamespace(
        id=channel["id"],
        name=channel["schemaName"],
        encoding=channel.get("schemaEncoding", "ros2msg"),
        data=channel["schema"].encode(),
    )
    return DecoderFactory().decoder_for(channel["encoding"], schema)


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


async def subscribe(req):
    ws = await connect(req["url"], req.get("subprotocol", LEGACY), req.get("timeout", 30))
    out = {
        "subprotocol": ws.subprotocol,
        "advertised": [],
        "counts": {},
        "joint_states": [],
        "phases": [],
        "probes": {},
        "tf_static_frames": 0,
        "robot_description_len": 0,
        "binary_other": 0,
        "status": [],
    }
    want = set(req.get("topics", []))
    # Topics subscribed to only once a /joint_states message stamped `later_after_s` arrived:
    # a subscriber that comes in the middle of the run.
    later = set(req.get("later", []))
    later_after = int(req.get("later_after_s", 0) * 1e9)
    later_channels = []
    by_sub = {}
    next_sub = 1
    asset_uri = None
    deadline = time.monotonic() + req.get("timeout", 30)
    try:
        while time.monotonic() < deadline:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=max(0.1, deadline - time.monotonic()))
            except (asyncio.TimeoutError, websockets.exceptions.ConnectionClosed):
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "status":
                    # level 0 info, 1 warning, 2 error ("Unknown channel ID" and the like)
                    out["status"].append([msg.get("level"), msg.get("message")])
                elif msg["op"] == "serverInfo":
                    out["server_info"] = {k: msg.get(k) for k in ("name", "capabilities", "supportedEncodings")}
                elif msg["op"] == "advertise":
                    subs = []
                    for ch in msg["channels"]:
                        out["advertised"].append(ch["topic"])
                        if ch["topic"] in later:
                            later_channels.append(ch)
                        elif ch["topic"] in want or req.get("all"):
                            by_sub[next_sub] = (ch["topic"], decoder(ch))
                            subs.append({"id": next_sub, "channelId": ch["id"]})
                            next_sub += 1
                    if subs:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            op = frame[0]
            if op == 4:  # fetchAssetResponse: request id, status, error length, error, data
                _, status, elen = struct.unpack_from("<IBI", frame, 1)
                err = frame[10 : 10 + elen].decode()
                out["asset"] = {"uri": asset_uri, "status": status, "error": err, "size": len(frame) - 10 - elen}
                continue
            if op != 1:
                out["binary_other"] += 1
                continue
            sub, t_ns = struct.unpack_from("<IQ", frame, 1)
            topic, dec = by_sub[sub]
            out["counts"][topic] = out["counts"].get(topic, 0) + 1
            if not req.get("decode", True):
                continue
            m = dec(frame[13:])
            if topic == "/joint_states":
                out["joint_states"].append([t_ns, stamp_ns(m), list(m.position)])
                out["joint_names"] = list(m.name)
                if later_channels and t_ns >= later_after:
                    subs = []
                    for ch in later_channels:
                        by_sub[next_sub] = (ch["topic"], decoder(ch))
                        subs.append({"id": next_sub, "channelId": ch["id"]})
                        next_sub += 1
                    later_channels = []
                    out["later_subscribed_at"] = t_ns
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            elif topic == "/imp/phase":
                out["phases"].append([t_ns, m.data])
            elif topic.startswith("/imp/probe/"):
                out["probes"].setdefault(topic, []).append([t_ns, m.data])
            elif topic == "/tf_static":
                out["tf_static_frames"] = len(m.transforms)
            elif topic == "/robot_description":
                out["robot_description_len"] = len(m.data)
                found = re.search(r'filename="(package://[^"]+)"', m.data)
                if req.get("asset") and found:
                    asset_uri = found.group(1)
                    await ws.send(json.dumps({"op": "fetchAsset", "uri": asset_uri, "requestId": 7}))
    finally:
        await ws.close()
    return out


async def stall(req):
    """Subscribes to every channel advertised in its first second, then reads nothing: with a
    small socket buffer, the server's queue for it fills."""
    u = urlparse(req["url"])
    deadline = time.monotonic() + 30
    while True:
        sock = socket.socket()
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        try:
            sock.connect((u.hostname, u.port))
            break
        except OSError:
            sock.close()
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.02)
    ws = await websockets.connect(req["url"], sock=sock, subprotocols=[req.get("subprotocol", LEGACY)], max_size=None, max_queue=1)
    subs = 0
    until = time.monotonic() + 1.0
    while time.monotonic() < until:
        try:
            frame = await asyncio.wait_for(ws.recv(), timeout=max(0.01, until - time.monotonic()))
        except asyncio.TimeoutError:
            break
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg["op"] == "advertise":
                s = [{"id": subs + i + 1, "channelId": ch["id"]} for i, ch in enumerate(msg["channels"])]
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": s}))
                subs += len(s)
    # Said now: the caller ends this process once the run is over.
    print(json.dumps({"subscribed": subs}), flush=True)
    # websockets stops reading the socket once its queue is full; the server's queue for this
    # client fills behind it.
    await asyncio.sleep(req.get("timeout", 10))
    return None


async def garbage(req):
    u = urlparse(req["url"])
    out = {}
    # Waits for the server; this client is used for the bad frames below.
    ws = await connect(req["url"], req.get("subprotocol", LEGACY), 30)
    # Not HTTP at all: the connection is closed.
    with socket.create_connection((u.hostname, u.port), timeout=10) as s:
        s.sendall(b"\x00\xffnot a websocket request\r\n\r\n" + bytes(range(256)))
        try:
            reply = s.recv(4096).decode(errors="replace")
            out["raw_reply"] = reply.split("\r\n")[0]
            # Then the server closes the connection.
            while s.recv(4096):
                pass
            out["raw_closed"] = True
        except ConnectionResetError:
            out["raw_reply"], out["raw_closed"] = "", True
        except socket.timeout:
            out["raw_closed"] = False
    # A WebSocket client that sends frames the protocol does not have, then a cut-off message.
    await ws.send("{not json")
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 999999}]}))
    await ws.send(b"\x63garbage")
    frames = 0
    closed = False
    try:
        while frames < 50:
            await asyncio.wait_for(ws.recv(), timeout=2)
            frames += 1
    except websockets.exceptions.ConnectionClosed:
        closed = True
    except asyncio.TimeoutError:
        pass
    out["ws_frames_after_garbage"] = frames
    out["ws_closed_by_server"] = closed
    # Another client disconnects in the middle of a frame: a header that announces 1000 bytes,
    # then 3 of them.
    ws = await connect(req["url"], req.get("subprotocol", LEGACY), 30)
    ws.transport.write(b"\x82\xfe\x03\xe8\x00\x00\x00\x00abc")
    ws.transport.abort()
    out["cut_off"] = True
    return out


def main():
    req = json.load(sys.stdin)
    mode = req.get("mode", "subscribe")
    fn = {"subscribe": subscribe, "stall": stall, "garbage": garbage}[mode]
    out = asyncio.run(fn(req))
    if out is not None:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
