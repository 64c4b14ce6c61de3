#!/usr/bin/env python3
"""Independent reference client for neurosym's ROS 2 interface.

This script behaves like a ROS 2 node running rmw_zenoh_cpp, written from the
wire conventions in shared/spec/ros2_zenoh.md with nothing but rosbags (CDR,
.msg parsing, RIHS01 hashes), eclipse-zenoh (transport, zenoh.ext attachment)
and the standard library. It shares no code with the Rust server, so the Rust
tests can check the server against it. See tests/ros2/requirements.txt.

Subcommands (common flags: --connect, --mode, --domain, --distro):
  hashes                      JSON {"<pkg>/msg/<Name>": "RIHS01_<hex>"} for the five types.
  run --frames FILE.json      publish frames as TrackedObjects / People, print what
                              comes back on the predicted-objects and markers topics.
  raw --key K --hex H         publish one raw payload (bad-input tests).
  graph                       liveliness get on @ros2_lv/<domain>/** and print the keys.

Output of `run` (one JSON object per line):
  stdout: one line per received sample, and nothing else:
    {"topic", "key", "type": "PredictedObjects"|"MarkerArray",
     "attachment": {"seq", "ts", "gid": hex} | null | {"invalid": hex},
     "received_ns", "msg": plain JSON (uint8 arrays such as UUIDs as hex; NaN/inf as null)}
    If the payload does not decode: "msg": null, "error": str, "payload": hex.
  stderr: one line per frame sent, for latency:
    {"published": seq, "topic", "stamp": seconds, "ns": wall ns (= attachment ts)}
    Other stderr lines are human logs starting with "rmw_node:".
Exit status: 0; 3 when --expect N was given and fewer than N samples arrived.

Frame file: a JSON list of {"stamp": s, "frame_id": "map", "type": "tracked"|"people",
"objects": [{"id", "x", "y", "vx", "vy", "label" (tracked; default 7 PEDESTRIAN)}]}.
Tracked objects get identity orientation and twist (vx, vy) (object frame == map frame);
--heading instead sets yaw = atan2(vy, vx) and twist = (speed, 0), Autoware style.
"""
import argparse
import dataclasses
import hashlib
import json
import math
import sys
import threading
import time
from pathlib import Path

import numpy as np
import zenoh
import zenoh.ext as zx
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

MSG_DIR = Path(__file__).resolve().parent / 'msg'
STORES = {'humble': Stores.ROS2_HUMBLE, 'jazzy': Stores.ROS2_JAZZY, 'kilted': Stores.ROS2_KILTED}
TRACKED = 'autoware_perception_msgs/msg/TrackedObjects'
PREDICTED = 'autoware_perception_msgs/msg/PredictedObjects'
PEOPLE = 'people_msgs/msg/People'
MARKERS = 'visualization_msgs/msg/MarkerArray'
MARKER = 'visualization_msgs/msg/Marker'
QOS_DEFAULT = '::,10:,:,:,,'  # reliable, volatile, keep-last 10 (§6)
INF_S, INF_NS = 9223372036, 854775807


def log(*a):
    print('rmw_node:', *a, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- types, hashes, CDR
def typestore(distro='jazzy'):
    """The distro's rosbags store plus the .msg files under tests/ros2/msg."""
    ts = get_typestore(STORES[distro])
    types = {}
    for f in sorted(MSG_DIR.glob('*/msg/*.msg')):
        types.update(get_types_from_msg(f.read_text(), f'{f.parent.parent.name}/msg/{f.stem}'))
    ts.register(types)
    return ts


def hashes(ts):
    return {t: ts.hash_rihs01(t) for t in (PREDICTED, TRACKED, PEOPLE, MARKERS, MARKER)}


def type_hash(ts, typename, distro):
    return 'TypeHashNotSupported' if distro == 'humble' else ts.hash_rihs01(typename)


def _default(ts, desc):
    kind, det = desc
    if kind.name == 'BASE':
        t = det[0]
        return '' if t in ('string', 'wstring') else False if t == 'bool' else \
            0.0 if t.startswith('float') else 0
    if kind.name == 'NAME':
        return build(ts, det)
    (ikind, idet), size = det
    n = size if kind.name == 'ARRAY' else 0
    if ikind.name == 'BASE' and idet[0] not in ('string', 'wstring'):
        return np.zeros(n, dtype=np.uint8 if idet[0] in ('byte', 'char', 'bool') else idet[0])
    return [_default(ts, (ikind, idet)) for _ in range(n)]


def build(ts, typename, **values):
    """A message of `typename` with default fields; nested dicts fill nested messages."""
    kw = {}
    for name, desc in ts.fielddefs[typename][1]:
        v = values.pop(name, None)
        if isinstance(v, dict):
            v = build(ts, desc[1], **v)
        kw[name] = _default(ts, desc) if v is None else v
    if values:
        raise KeyError(f'{typename} has no fields {sorted(values)}')
    return ts.types[typename](**kw)


def to_json(v):
    """rosbags message -> plain JSON (uint8 arrays as hex, NaN/inf as null)."""
    if dataclasses.is_dataclass(v):
        return {f.name: to_json(getattr(v, f.name)) for f in dataclasses.fields(v)
                if not str(f.type).startswith('ClassVar')}  # skip constants, __msgtype__
    if isinstance(v, np.ndarray):
        return v.tobytes().hex() if v.dtype == np.uint8 else [to_json(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [to_json(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def stamp_msg(stamp):
    sec, nsec = divmod(round(float(stamp) * 1e9), 10**9)
    return {'sec': sec, 'nanosec': nsec}


def uuid_bytes(ident):
    s = str(ident)
    try:
        if len(s) == 32:
            return bytes.fromhex(s)
    except ValueError:
        pass
    return hashlib.sha256(s.encode()).digest()[:16]


def frame_msg(ts, frame, heading=False):
    """(typename, message) for one frame of the frames file."""
    header = {'stamp': stamp_msg(frame['stamp']), 'frame_id': frame.get('frame_id', 'map')}
    objs = frame.get('objects', [])
    if frame['type'] == 'people':
        people = [build(ts, 'people_msgs/msg/Person', name=str(o['id']), reliability=1.0,
                        position={'x': float(o['x']), 'y': float(o['y'])},
                        velocity={'x': float(o.get('vx', 0)), 'y': float(o.get('vy', 0))})
                  for o in objs]
        return PEOPLE, build(ts, PEOPLE, header=header, people=people)
    if frame['type'] != 'tracked':
        raise ValueError(f"frame type must be 'tracked' or 'people', not {frame['type']!r}")
    P = 'autoware_perception_msgs/msg/'
    out = []
    for o in objs:
        vx, vy = float(o.get('vx', 0)), float(o.get('vy', 0))
        quat, twist, avail = {'w': 1.0}, {'x': vx, 'y': vy}, 0
        if heading:
            yaw = math.atan2(vy, vx)
            quat = {'z': math.sin(yaw / 2), 'w': math.cos(yaw / 2)}
            twist, avail = {'x': math.hypot(vx, vy)}, 2
        out.append(build(
            ts, P + 'TrackedObject',
            object_id={'uuid': np.frombuffer(uuid_bytes(o['id']), dtype=np.uint8).copy()},
            existence_probability=1.0,
            classification=[build(ts, P + 'ObjectClassification',
                                  label=int(o.get('label', 7)), probability=1.0)],
            kinematics={
                'pose_with_covariance': {'pose': {'position': {'x': float(o['x']), 'y': float(o['y'])},
                                                  'orientation': quat}},
                'twist_with_covariance': {'twist': {'linear': twist}},
                'orientation_availability': avail,
                'is_stationary': vx == 0 and vy == 0},
            shape={'type': 1, 'dimensions': {'x': 0.6, 'y': 0.6, 'z': 1.7}}))  # CYLINDER
    return TRACKED, build(ts, TRACKED, header=header, objects=out)


# ---------------------------------------------------------------- keys, tokens, GID, attachment
def fqn(namespace, name):
    return name if name.startswith('/') else namespace.rstrip('/') + '/' + name


def dds_type(typename):
    pkg, kind, name = typename.split('/')
    return f'{pkg}::{kind}::dds_::{name}_'


def topic_key(domain, topic_fqn, typename, thash):
    """§2: <domain>/<fqn stripped>/<dds type>/<hash>."""
    return f"{domain}/{topic_fqn.strip('/')}/{dds_type(typename)}/{thash}"


def mangle(s):
    return s.replace('/', '%')


def qos_chunk(reliability=1, durability=2, history=1, depth=10, deadline=(INF_S, INF_NS),
              lifespan=(INF_S, INF_NS), liveliness=1, lease=(INF_S, INF_NS)):
    """§6: R:D:H,N:DLs,DLns:LSs,LSns:LV,LVs,LVns, a slot empty when it is the default."""
    def v(x, d):
        return '' if x == d else str(x)
    dl, ls, lv = ([v(a, INF_S), v(b, INF_NS)] for a, b in (deadline, lifespan, lease))
    return (f'{v(reliability, 1)}:{v(durability, 2)}:{v(history, 1)},{v(depth, 42)}:'
            f'{dl[0]},{dl[1]}:{ls[0]},{ls[1]}:{v(liveliness, 1)},{lv[0]},{lv[1]}')


def node_token(domain, zid, nid, namespace, node, enclave='/'):
    return f'@ros2_lv/{domain}/{zid}/{nid}/{nid}/NN/{mangle(enclave)}/{mangle(namespace)}/{mangle(node)}'


def entity_token(domain, zid, nid, eid, kind, namespace, node, topic_fqn, typename, thash,
                 qos=QOS_DEFAULT, enclave='/'):
    return (f'@ros2_lv/{domain}/{zid}/{nid}/{eid}/{kind}/{mangle(enclave)}/{mangle(namespace)}/'
            f'{mangle(node)}/{mangle(topic_fqn)}/{mangle(dds_type(typename))}/{mangle(thash)}/{qos}')


def gid(token_key):
    """§5: XXH3-128 of the liveliness key, u128 little-endian; sha256-derived without xxhash."""
    try:
        import xxhash
        return xxhash.xxh3_128_intdigest(token_key.encode()).to_bytes(16, 'little')
    except ImportError:
        return hashlib.sha256(token_key.encode()).digest()[:16]


def attachment(seq, ts_ns, gid16):
    """§4: z_serialize((i64 seq, i64 ts, 16-byte gid)) = 8 + 8 + 0x10 + 16 = 33 bytes."""
    b = zx.z_serialize((zx.Int64(seq), zx.Int64(ts_ns), bytes(gid16))).to_bytes()
    assert len(b) == 33 and b[16] == 0x10, b.hex()
    return b


def parse_attachment(b):
    if len(b) != 33 or b[16] != 0x10:
        return {'invalid': b.hex()}
    seq, ts_ns, g = zx.z_deserialize(tuple[zx.Int64, zx.Int64, bytes], zenoh.ZBytes(b))
    return {'seq': seq, 'ts': ts_ns, 'gid': g.hex()}


# ---------------------------------------------------------------- zenoh session
def open_session(args):
    config = getattr(args, 'config', None)
    conf = zenoh.Config.from_file(config) if config else zenoh.Config()
    for item in getattr(args, 'cfg', []):  # KEY:JSON5, as the Rust tools' --cfg
        key, value = item.split(':', 1)
        conf.insert_json5(key, value)
    conf.insert_json5('mode', json.dumps(args.mode))
    conf.insert_json5('connect/endpoints', json.dumps(args.connect.split(',')))
    conf.insert_json5('scouting/multicast/enabled', 'false')
    conf.insert_json5('timestamping/enabled', 'true')  # as the ROS default session config
    return zenoh.open(conf)


class Node:
    """A session plus the ids, tokens and publishers of one ROS node (§5, §6)."""

    def __init__(self, args, ts):
        self.args, self.ts, self.session = args, ts, open_session(args)
        self.zid, self.next_id, self.tokens = str(self.session.zid()), 0, []
        self.nid = self._id()
        self._token(node_token(args.domain, self.zid, self.nid, args.namespace, args.node_name))

    def _id(self):
        self.next_id += 1
        return self.next_id - 1

    def _token(self, key):
        self.tokens.append((key, self.session.liveliness().declare_token(key)))
        return key

    def _entity(self, kind, topic, typename):
        t_fqn = fqn(self.args.namespace, topic)
        thash = type_hash(self.ts, typename, self.args.distro)
        tok = self._token(entity_token(self.args.domain, self.zid, self.nid, self._id(), kind,
                                       self.args.namespace, self.args.node_name, t_fqn, typename, thash))
        return t_fqn, topic_key(self.args.domain, t_fqn, typename, thash), tok

    def publisher(self, topic, typename):
        t_fqn, key, tok = self._entity('MP', topic, typename)
        pub = self.session.declare_publisher(key, reliability=zenoh.Reliability.RELIABLE,
                                             congestion_control=zenoh.CongestionControl.DROP)
        return {'topic': t_fqn, 'key': key, 'pub': pub, 'gid': gid(tok), 'seq': 0}

    def subscription(self, topic, typename, callback):
        t_fqn, key, _ = self._entity('MS', topic, typename)
        return self.session.declare_subscriber(key, lambda s: callback(t_fqn, typename, s))


def publish(p, payload, with_attachment=True):
    p['seq'] += 1
    now = time.time_ns()
    att = attachment(p['seq'], now, p['gid']) if with_attachment else None
    p['pub'].put(payload, attachment=att)
    return now


# ---------------------------------------------------------------- subcommands
def cmd_hashes(args):
    print(json.dumps(hashes(typestore(args.distro)), indent=1))


def cmd_run(args):
    ts = typestore(args.distro)
    frames = json.loads(Path(args.frames).read_text())
    lock, done, received = threading.Lock(), threading.Event(), [0]

    samples = []  # decoded after the run: a callback only stamps and keeps the sample

    def on_sample(topic, typename, sample):
        now = time.time_ns()
        attachment = sample.attachment.to_bytes() if sample.attachment is not None else None
        with lock:
            samples.append((topic, str(sample.key_expr), typename, attachment,
                            sample.payload.to_bytes(), now))
            received[0] += 1
            if args.expect is not None and received[0] >= args.expect:
                done.set()

    def report(topic, key, typename, attachment, raw, now):
        line = {'topic': topic, 'key': key, 'type': typename.rsplit('/', 1)[1],
                'attachment': None, 'received_ns': now}
        if attachment is not None:
            line['attachment'] = parse_attachment(attachment)
        try:
            line['msg'] = to_json(ts.deserialize_cdr(raw, typename))
        except Exception as e:  # bad payloads are reported, not fatal
            line.update(msg=None, error=f'{type(e).__name__}: {e}', payload=raw.hex())
        print(json.dumps(line), flush=True)

    payloads = []  # serialize everything up front so the send loop keeps its rate
    for frame in frames:
        typename, msg = frame_msg(ts, frame, args.heading)
        payloads.append((typename, frame['stamp'], bytes(ts.serialize_cdr(msg, typename))))
    node = Node(args, ts)
    try:
        pubs = {TRACKED: node.publisher(args.tracked_topic, TRACKED),
                PEOPLE: node.publisher(args.people_topic, PEOPLE)}
        subs = [node.subscription(args.predicted_topic, PREDICTED, on_sample),
                node.subscription(args.markers_topic, MARKERS, on_sample)]
        log('zid', node.zid, 'tokens:', *[k for k, _ in node.tokens])
        time.sleep(args.settle_s)
        t0 = time.monotonic()
        for i, (typename, stamp, payload) in enumerate(payloads):
            if args.rate_hz > 0:
                time.sleep(max(0.0, t0 + i / args.rate_hz - time.monotonic()))
            p = pubs[typename]
            ns = publish(p, payload)
            with lock:
                print(json.dumps({'published': p['seq'], 'topic': p['topic'], 'stamp': stamp,
                                  'ns': ns}), file=sys.stderr, flush=True)
        done.wait(args.linger_s)
        with lock:
            n = received[0]
        for s in subs:
            s.undeclare()
    finally:
        node.session.close()
    for sample in samples[:n]:
        report(*sample)
    log(f'received {n} samples')
    return 3 if args.expect is not None and n < args.expect else 0


def cmd_raw(args):
    session = open_session(args)
    try:
        pub = session.declare_publisher(args.key)
        time.sleep(args.settle_s)
        p = {'pub': pub, 'seq': args.seq - 1, 'gid': gid(args.key)}
        ns = publish(p, bytes.fromhex(args.hex), not args.no_attachment)
        print(json.dumps({'published': p['seq'], 'key': args.key, 'ns': ns}),
              file=sys.stderr, flush=True)
        time.sleep(0.5)  # let it flush before closing
    finally:
        session.close()


def cmd_graph(args):
    session = open_session(args)
    try:
        replies = session.liveliness().get(f'@ros2_lv/{args.domain}/**', timeout=args.timeout_s)
        for k in sorted({str(r.ok.key_expr) for r in replies if r.ok is not None}):
            print(k)
    finally:
        session.close()


def main(argv=None):
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument('--connect', default='tcp/127.0.0.1:7447', help='zenoh endpoint (router); several separated by commas')
    common.add_argument('--mode', choices=['client', 'peer'], default='client')
    common.add_argument('--config', help='a zenoh configuration file (JSON5), e.g. TLS and credentials')
    common.add_argument('--cfg', action='append', default=[], metavar='KEY:JSON5',
                        help='a zenoh setting over the file (repeatable)')
    common.add_argument('--domain', type=int, default=0, help='ROS_DOMAIN_ID')
    common.add_argument('--distro', choices=sorted(STORES), default='jazzy')
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = ap.add_subparsers(dest='cmd', required=True)
    sub.add_parser('hashes', parents=[common]).set_defaults(fn=cmd_hashes)
    r = sub.add_parser('run', parents=[common])
    r.add_argument('--frames', required=True)
    r.add_argument('--namespace', default='/')
    r.add_argument('--node-name', default='test_tracker')
    r.add_argument('--tracked-topic', default='/perception/object_recognition/tracking/objects')
    r.add_argument('--people-topic', default='/people')
    r.add_argument('--predicted-topic', default='/neurosym/predicted_objects')
    r.add_argument('--markers-topic', default='/neurosym/markers')
    r.add_argument('--settle-s', type=float, default=1.0)
    r.add_argument('--rate-hz', type=float, default=10.0, help='0 = as fast as possible')
    r.add_argument('--linger-s', type=float, default=2.0)
    r.add_argument('--expect', type=int, default=None, help='stop after N received samples')
    r.add_argument('--heading', action='store_true', help='yaw from velocity, twist in object frame')
    r.set_defaults(fn=cmd_run)
    w = sub.add_parser('raw', parents=[common])
    w.add_argument('--key', required=True)
    w.add_argument('--hex', required=True, help='payload bytes, hex')
    w.add_argument('--no-attachment', action='store_true')
    w.add_argument('--seq', type=int, default=1)
    w.add_argument('--settle-s', type=float, default=1.0)
    w.set_defaults(fn=cmd_raw)
    g = sub.add_parser('graph', parents=[common])
    g.add_argument('--timeout-s', type=float, default=2.0)
    g.set_defaults(fn=cmd_graph)
    args = ap.parse_args(argv)
    return args.fn(args) or 0


if __name__ == '__main__':
    sys.exit(main())
