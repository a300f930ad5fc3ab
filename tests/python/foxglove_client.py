"""A Foxglove WebSocket client that is not qftr's: the `websockets` package and Google's
`protobuf` runtime, following the Foxglove WebSocket protocol (subprotocol
`foxglove.sdk.v1`, the Foxglove SDK server's; its advertisements carry inline schemas): read the server's `advertise`, subscribe to every channel, and
decode each binary `MessageData` frame (opcode 1: subscription id u32, log time u64, payload)
with the schema the channel advertised (a protobuf FileDescriptorSet, base64).

usage: python3 foxglove_client.py URL SECONDS OUT.json
OUT.json: {"channels": {topic: schemaName}, "scan": {...}, "tracks": {...}, "counts": {...}}:
the first decoded `foxglove.LaserScan` (a NaN range, no return, as null) and the first
`foxglove.SceneUpdate` with an entity.
"""

import base64
import json
import math
import struct
import sys
import time

from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory
from websockets.sync.client import connect


def message_class(schema_name, schema_b64):
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


def main(url, seconds, out_path):
    out = {"channels": {}, "scan": None, "tracks": None, "counts": {}}
    classes, topics = {}, {}
    end = time.time() + seconds
    with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=10) as ws:
        next_sub = 1
        while time.time() < end and (out["scan"] is None or out["tracks"] is None):
            try:
                frame = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "advertise":
                    subs = []
                    for ch in msg["channels"]:
                        out["channels"][ch["topic"]] = ch["schemaName"]
                        assert ch["encoding"] == "protobuf", ch
                        classes[next_sub] = message_class(ch["schemaName"], ch["schema"])
                        topics[next_sub] = ch["topic"]
                        subs.append({"id": next_sub, "channelId": ch["id"]})
                        next_sub += 1
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            if frame[0] != 1:
                continue
            sub, _log_time = struct.unpack_from("<IQ", frame, 1)
            if sub not in classes:
                continue
            m = classes[sub].FromString(frame[13:])
            topic = topics[sub]
            out["counts"][topic] = out["counts"].get(topic, 0) + 1
            if topic.startswith("/laser/") and out["scan"] is None:
                out["scan"] = {
                    "topic": topic,
                    "frame_id": m.frame_id,
                    "start_angle": m.start_angle,
                    "end_angle": m.end_angle,
                    "ranges": [None if math.isnan(x) else x for x in m.ranges],
                    "stamp": m.timestamp.seconds + m.timestamp.nanos * 1e-9,
                }
            if topic == "/tracks" and out["tracks"] is None and len(m.entities) > 0:
                out["tracks"] = json_format.MessageToDict(m)
    with open(out_path, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), sys.argv[3])
