"""Reads an `imp run --record` MCAP file with two independent readers and reports what it holds.

Input (JSON on stdin): {"path": FILE, "base": LINK, "tip": LINK, "samples": N}, or
{"path": FILE, "truncated": true} for a file a full disk cut short (see read_truncated).
Output (JSON on stdout):
  mcap:    PyPI `mcap` + `mcap-ros2-support`: the header profile, per topic its schema name,
           schema encoding, message encoding and count; every message decoded.
  rosbags: `rosbags` (AnyReader, types only from the file's embedded definitions): per topic
           its type and count; every message deserialized.
  joint_states: [[t_ns, [q...]], ...] and joint names;
  phases:  [[t_ns, text], ...] from /imp/phase;
  captures: [[t_ns, {name, phase, t_s, value | position_m, orientation_xyzw}], ...] from /imp/captures;
  robot_description_len, static_frames;
  poses:   up to N [t_ns, q, [x, y, z], [qx, qy, qz, qw]]: the tip in the base frame, composed
           from /tf (that sample's message) and /tf_static;
  refs:    per reference frame imp/<element>, its parent frame and count.
"""

import json
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader


def quat_to_mat(x, y, z, w):
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def mat_to_quat(r):
    # Shepperd's method.
    t = np.trace(r)
    if t > 0:
        s = np.sqrt(t + 1.0) * 2
        return [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    i = int(np.argmax(np.diag(r)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k]) * 2
    q = [0.0, 0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    q[3] = (r[k, j] - r[j, k]) / s
    return q


def to_h(tr):
    h = np.eye(4)
    r = tr.rotation
    h[:3, :3] = quat_to_mat(r.x, r.y, r.z, r.w)
    t = tr.translation
    h[:3, 3] = [t.x, t.y, t.z]
    return h


def compose(edges, base, tip):
    """The tip's pose in the base frame from child -> (parent, 4x4) edges."""
    h = np.eye(4)
    link = tip
    for _ in range(len(edges) + 1):
        if link == base:
            return h
        parent, e = edges[link]
        h = e @ h
        link = parent
    raise ValueError(f"{tip} does not hang below {base}")


def read_mcap(path, req):
    out = {"topics": {}, "joint_states": [], "phases": [], "poses": [], "refs": {}}
    static = {}
    tf_by_time = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out["profile"] = reader.get_header().profile
        for schema, channel, message, msg in reader.iter_decoded_messages():
            t = out["topics"].setdefault(
                channel.topic,
                {
                    "schema": schema.name,
                    "schema_encoding": schema.encoding,
                    "message_encoding": channel.message_encoding,
                    "count": 0,
                    "latched": "durability: 1" in channel.metadata.get("offered_qos_profiles", ""),
                },
            )
            t["count"] += 1
            if channel.topic == "/joint_states":
                out["names"] = list(msg.name)
                stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                assert stamp == message.log_time, (stamp, message.log_time)
                out["joint_states"].append([message.log_time, list(msg.position)])
            elif channel.topic == "/imp/phase":
                out["phases"].append([message.log_time, msg.data])
            elif channel.topic == "/imp/captures":
                out.setdefault("captures", []).append([message.log_time, json.loads(msg.data)])
            elif channel.topic == "/robot_description":
                out["robot_description_len"] = len(msg.data)
            elif channel.topic == "/tf_static":
                for ts in msg.transforms:
                    static[ts.child_frame_id] = (ts.header.frame_id, to_h(ts.transform))
            elif channel.topic == "/tf":
                for ts in msg.transforms:
                    if ts.child_frame_id.startswith("imp/"):
                        r = out["refs"].setdefault(
                            ts.child_frame_id, {"parent": ts.header.frame_id, "count": 0}
                        )
                        r["count"] += 1
                    else:
                        tf_by_time.setdefault(message.log_time, {})[ts.child_frame_id] = (
                            ts.header.frame_id,
                            to_h(ts.transform),
                        )
    out["static_frames"] = sorted(static)
    q_at = dict((t, q) for t, q in out["joint_states"])
    times = sorted(tf_by_time)
    n = max(1, int(req.get("samples", 5)))
    picks = [times[int(i * (len(times) - 1) / max(1, n - 1))] for i in range(n)] if times else []
    for t in dict.fromkeys(picks):
        edges = dict(static)
        edges.update(tf_by_time[t])
        h = compose(edges, req["base"], req["tip"])
        out["poses"].append([t, q_at[t], list(h[:3, 3]), mat_to_quat(h[:3, :3])])
    return out


def read_rosbags(path):
    topics = {}
    with AnyReader([Path(path)]) as reader:
        for conn, _t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            t = topics.setdefault(conn.topic, {"type": conn.msgtype, "count": 0})
            t["count"] += 1
    return {"topics": topics}


def read_truncated(path):
    """A file cut short (a full disk): the messages of its complete chunks, read in order with
    the streaming reader, decoded, up to the first record that cannot be read."""
    from mcap.stream_reader import StreamReader
    from mcap.records import Channel, Chunk, Message, Schema

    out = {"messages": 0, "chunks": 0, "topics": {}, "last_t_ns": None, "monotonic": True, "error": None}
    decoders = DecoderFactory()
    schemas, channels, decode = {}, {}, {}
    with open(path, "rb") as f:
        try:
            # skip_magic=False: the file must open with MCAP's magic; emit_chunks=False
            # expands each complete chunk into its records.
            for rec in StreamReader(f, skip_magic=False, emit_chunks=False, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    sch = schemas[rec.schema_id]
                    decode[rec.id] = decoders.decoder_for(rec.message_encoding, sch)
                elif isinstance(rec, Message):
                    ch = channels[rec.channel_id]
                    decode[rec.channel_id](rec.data)
                    out["messages"] += 1
                    out["topics"][ch.topic] = out["topics"].get(ch.topic, 0) + 1
                    if ch.topic == "/joint_states":
                        last = out["last_t_ns"]
                        if last is not None and rec.log_time < last:
                            out["monotonic"] = False
                        out["last_t_ns"] = rec.log_time
        except Exception as e:  # the cut: a record that runs past the end of the file
            out["error"] = f"{type(e).__name__}: {e}"
    return out


def main():
    req = json.load(sys.stdin)
    if req.get("truncated"):
        json.dump({"truncated": read_truncated(req["path"])}, sys.stdout)
        return
    out = {"mcap": read_mcap(req["path"], req), "rosbags": read_rosbags(req["path"])}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
