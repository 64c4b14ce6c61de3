"""Self-check of the reference ROS 2 client (rmw_node.py); needs no neurosym server.

Run: /tmp/ros2-venv/bin/python -m pytest -q tests/ros2/test_client.py
The numbered sections refer to shared/spec/ros2_zenoh.md.
"""
import json
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh

sys.path.insert(0, str(Path(__file__).resolve().parent))
import rmw_node as rn  # noqa: E402

SCRIPT = Path(__file__).resolve().parent / 'rmw_node.py'
# §10 reference hashes.
REF = {
    'std_msgs/msg/String': 'RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18',
    'geometry_msgs/msg/Point': 'RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881',
    'nav_msgs/msg/Path': 'RIHS01_1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b',
    rn.MARKERS: 'RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf',
    rn.MARKER: 'RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0',
    rn.PREDICTED: 'RIHS01_b63151309c3323bb6e3f09c54b3358aa53a8e66937a1cde15c5d5ede1ef80a08',
    rn.TRACKED: 'RIHS01_3559bd4e62ce8a4d96e32720c02bbe656cc090bb2b3f3f91f52a7c3ab095417a',
    rn.PEOPLE: 'RIHS01_9ea98a5e58f833a9532957bca23a6b8006a12885d5a16c8ca41dd901d10c33b6',
}
ZID = '8b20917502ee955ac4476e0266340d5c'


@pytest.fixture(scope='module')
def ts():
    return rn.typestore('jazzy')


@pytest.mark.parametrize('distro', ['jazzy', 'kilted', 'humble'])
def test_hashes_match_spec(distro):
    store = rn.typestore(distro)  # the definitions hash the same under every store
    for t, h in REF.items():
        assert store.hash_rihs01(t) == h, t


def test_hashes_cli():
    out = subprocess.run([sys.executable, str(SCRIPT), 'hashes'], capture_output=True, text=True,
                         check=True, timeout=60).stdout
    got = json.loads(out)
    assert got == {t: REF[t] for t in (rn.PREDICTED, rn.TRACKED, rn.PEOPLE, rn.MARKERS, rn.MARKER)}


def test_tracked_roundtrip(ts):
    frame = {'stamp': 12.25, 'frame_id': 'map', 'type': 'tracked', 'objects': [
        {'id': '00112233445566778899aabbccddeeff', 'x': 1.5, 'y': -2.0, 'vx': 0.5, 'vy': 0.25},
        {'id': 'ped-7', 'x': 3.0, 'y': 4.0, 'vx': 0.0, 'vy': 0.0, 'label': 6}]}
    t, msg = rn.frame_msg(ts, frame)
    assert t == rn.TRACKED
    raw = bytes(ts.serialize_cdr(msg, t))
    assert raw[:4] == b'\x00\x01\x00\x00'  # §3 little-endian CDR header
    back = rn.to_json(ts.deserialize_cdr(raw, t))
    assert back == rn.to_json(msg)
    assert back['header'] == {'stamp': {'sec': 12, 'nanosec': 250000000}, 'frame_id': 'map'}
    o0, o1 = back['objects']
    assert o0['object_id']['uuid'] == '00112233445566778899aabbccddeeff'
    assert o1['object_id']['uuid'] == rn.hashlib.sha256(b'ped-7').hexdigest()[:32]
    assert o0['classification'] == [{'label': 7, 'probability': 1.0}]
    assert o1['classification'][0]['label'] == 6
    k = o0['kinematics']
    assert k['pose_with_covariance']['pose']['position'] == {'x': 1.5, 'y': -2.0, 'z': 0.0}
    assert k['twist_with_covariance']['twist']['linear'] == {'x': 0.5, 'y': 0.25, 'z': 0.0}
    assert len(k['pose_with_covariance']['covariance']) == 36
    assert o1['kinematics']['is_stationary'] is True
    # Big-endian CDR (header 00 00) must decode to the same message (§3: a reader accepts both).
    be = bytes(ts.serialize_cdr(msg, t, little_endian=False))
    assert be[:4] == b'\x00\x00\x00\x00' and rn.to_json(ts.deserialize_cdr(be, t)) == back


def test_heading_mode(ts):
    frame = {'stamp': 0, 'type': 'tracked', 'objects': [{'id': 'a', 'x': 0, 'y': 0, 'vx': 0, 'vy': 2}]}
    k = rn.to_json(rn.frame_msg(ts, frame, heading=True)[1])['objects'][0]['kinematics']
    q = k['pose_with_covariance']['pose']['orientation']
    assert q['z'] == pytest.approx(2 ** -0.5) and q['w'] == pytest.approx(2 ** -0.5)
    assert k['twist_with_covariance']['twist']['linear']['x'] == pytest.approx(2.0)
    assert k['orientation_availability'] == 2


def test_people_roundtrip_and_bytes(ts):
    frame = {'stamp': 3.5, 'frame_id': 'map', 'type': 'people',
             'objects': [{'id': 'bob', 'x': 1.0, 'y': 2.0, 'vx': 0.5, 'vy': -0.5}]}
    t, msg = rn.frame_msg(ts, frame)
    raw = bytes(ts.serialize_cdr(msg, t))
    # Hand-built XCDR1 (§3): alignment counted from after the 4-byte header.
    body = struct.pack('<iI', 3, 500000000) + struct.pack('<I', 4) + b'map\0'  # header, 16 B
    body += struct.pack('<I', 1) + struct.pack('<I', 4) + b'bob\0'           # 1 person, name: 28 B
    body += b'\0' * 4 + struct.pack('<7d', 1.0, 2.0, 0.0, 0.5, -0.5, 0.0, 1.0)  # pad to 8
    body += struct.pack('<II', 0, 0)                                         # tagnames, tags
    assert raw == b'\x00\x01\x00\x00' + body
    back = rn.to_json(ts.deserialize_cdr(raw, t))
    assert back['people'] == [{'name': 'bob', 'position': {'x': 1.0, 'y': 2.0, 'z': 0.0},
                               'velocity': {'x': 0.5, 'y': -0.5, 'z': 0.0}, 'reliability': 1.0,
                               'tagnames': [], 'tags': []}]


def test_attachment_layout():
    gid = bytes(range(0xA0, 0xB0))
    att = rn.attachment(1, 1_700_000_000_123_456_789, gid)
    assert len(att) == 33 and att[16] == 0x10
    assert struct.unpack('<qqB16s', att) == (1, 1_700_000_000_123_456_789, 16, gid)
    assert rn.parse_attachment(att) == {'seq': 1, 'ts': 1_700_000_000_123_456_789, 'gid': gid.hex()}
    assert rn.parse_attachment(att[:-1]) == {'invalid': att[:-1].hex()}


def test_gid_is_xxh3_128_le():
    key = '@ros2_lv/0/x/0/1/MP/%/%/n/%t/std_msgs::msg::dds_::String_/RIHS01_0/::,10:,:,:,,'
    g = rn.gid(key)
    assert len(g) == 16 and g != rn.gid(key + 'x')
    xxhash = pytest.importorskip('xxhash')
    assert g == xxhash.xxh3_128_digest(key.encode())[::-1]  # digest is big-endian; GID = u128 LE


def test_qos_chunks():  # §6 examples
    assert rn.qos_chunk() == '::,10:,:,:,,'
    assert rn.qos_chunk(reliability=2, depth=5) == '2::,5:,:,:,,'
    assert rn.qos_chunk(durability=1, depth=1) == ':1:,1:,:,:,,'
    assert rn.qos_chunk(durability=1, depth=1000, lifespan=(10, 0)) == ':1:,1000:,:10,0:,,'
    assert rn.qos_chunk(depth=7) == '::,7:,:,:,,'


def test_tokens(ts):
    h = ts.hash_rihs01('std_msgs/msg/String')
    tok = rn.entity_token(2, ZID, 0, 10, 'MP', '/', 'talker', '/chatter', 'std_msgs/msg/String', h,
                          qos=rn.qos_chunk(depth=7))
    assert tok == (f'@ros2_lv/2/{ZID}/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/'
                   'RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/::,7:,:,:,,')
    assert rn.node_token(0, ZID, 0, '/', 'test_tracker') == f'@ros2_lv/0/{ZID}/0/0/NN/%/%/test_tracker'
    assert rn.node_token(0, ZID, 3, '/robot1', 'n') == f'@ros2_lv/0/{ZID}/3/3/NN/%/%robot1/n'
    tok = rn.entity_token(0, ZID, 0, 3, 'MS', '/robot1', 'test_tracker',
                          rn.fqn('/robot1', 'neurosym/predicted_objects'), rn.PREDICTED,
                          'TypeHashNotSupported')
    assert tok == (f'@ros2_lv/0/{ZID}/0/3/MS/%/%robot1/test_tracker/%robot1%neurosym%predicted_objects/'
                   'autoware_perception_msgs::msg::dds_::PredictedObjects_/TypeHashNotSupported/::,10:,:,:,,')


def test_keys(ts):
    assert rn.topic_key(0, '/chatter', 'std_msgs/msg/String', ts.hash_rihs01('std_msgs/msg/String')) == \
        '0/chatter/std_msgs::msg::dds_::String_/' + REF['std_msgs/msg/String']
    topic = '/perception/object_recognition/tracking/objects'
    jazzy = rn.topic_key(0, topic, rn.TRACKED, rn.type_hash(ts, rn.TRACKED, 'jazzy'))
    assert jazzy == ('0/perception/object_recognition/tracking/objects/'
                     'autoware_perception_msgs::msg::dds_::TrackedObjects_/' + REF[rn.TRACKED])
    humble = rn.topic_key(5, '/people', rn.PEOPLE, rn.type_hash(ts, rn.PEOPLE, 'humble'))
    assert humble == '5/people/people_msgs::msg::dds_::People_/TypeHashNotSupported'
    assert rn.fqn('/', 'people') == '/people' and rn.fqn('/r1', '/abs') == '/abs'


# ---------------------------------------------------------------- end to end, with a fake server
def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def fake_server(ts):
    """A zenoh router plus a toy 'server' that answers each TrackedObjects with a
    PredictedObjects (echoing the header and UUIDs) and a MarkerArray without attachment."""
    port = _free_port()
    conf = zenoh.Config()
    conf.insert_json5('mode', '"router"')
    conf.insert_json5('listen/endpoints', json.dumps([f'tcp/127.0.0.1:{port}']))
    conf.insert_json5('scouting/multicast/enabled', 'false')
    router = zenoh.open(conf)
    args = type('A', (), {'mode': 'client', 'connect': f'tcp/127.0.0.1:{port}'})
    s = rn.open_session(args)
    key = lambda topic, t: rn.topic_key(0, topic, t, ts.hash_rihs01(t))  # noqa: E731
    pred = s.declare_publisher(key('/neurosym/predicted_objects', rn.PREDICTED))
    mark = s.declare_publisher(key('/neurosym/markers', rn.MARKERS))
    got, seq = [], [0]

    def on_tracked(sample):
        got.append(rn.parse_attachment(sample.attachment.to_bytes()))
        m = ts.deserialize_cdr(sample.payload.to_bytes(), rn.TRACKED)
        objs = [rn.build(ts, 'autoware_perception_msgs/msg/PredictedObject', object_id=o.object_id)
                for o in m.objects]
        seq[0] += 1
        pred.put(bytes(ts.serialize_cdr(rn.build(ts, rn.PREDICTED, header=m.header, objects=objs),
                                        rn.PREDICTED)),
                 attachment=rn.attachment(seq[0], time.time_ns(), b'\x42' * 16))
        mark.put(bytes(ts.serialize_cdr(rn.build(ts, rn.MARKERS), rn.MARKERS)))

    sub = s.declare_subscriber(key('/perception/object_recognition/tracking/objects', rn.TRACKED),
                               on_tracked)
    yield port, got
    sub.undeclare()
    s.close()
    router.close()


def test_end_to_end_with_fake_server(tmp_path, fake_server):
    port, got = fake_server
    frames = [{'stamp': 1.0 + i / 10, 'frame_id': 'map', 'type': 'tracked',
               'objects': [{'id': '0123456789abcdef0123456789abcdef', 'x': i, 'y': 0, 'vx': 1, 'vy': 0}]}
              for i in range(3)]
    path = tmp_path / 'frames.json'
    path.write_text(json.dumps(frames))
    base = [sys.executable, str(SCRIPT)]
    ep = ['--connect', f'tcp/127.0.0.1:{port}']
    graph_proc = None
    run = subprocess.Popen(base + ['run'] + ep + ['--frames', str(path), '--settle-s', '1.0',
                                                  '--expect', '6', '--linger-s', '5'],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(0.8)  # tokens are up, frames not sent yet
        graph_proc = subprocess.run(base + ['graph'] + ep, capture_output=True, text=True, timeout=30)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, err
    lines = [json.loads(x) for x in out.splitlines()]
    published = [json.loads(x) for x in err.splitlines() if x.startswith('{')]
    assert [p['published'] for p in published] == [1, 2, 3]
    assert [g['seq'] for g in got] == [1, 2, 3] and len({g['gid'] for g in got}) == 1
    assert [g['ts'] for g in got] == [p['ns'] for p in published]
    preds = [x for x in lines if x['type'] == 'PredictedObjects']
    marks = [x for x in lines if x['type'] == 'MarkerArray']
    assert len(preds) == 3 and len(marks) == 3
    assert preds[0]['topic'] == '/neurosym/predicted_objects'
    assert preds[0]['key'].endswith('::PredictedObjects_/' + REF[rn.PREDICTED])
    assert sorted(p['attachment']['seq'] for p in preds) == [1, 2, 3]
    assert preds[0]['attachment']['gid'] == '42' * 16
    assert preds[0]['msg']['objects'][0]['object_id']['uuid'] == '0123456789abcdef0123456789abcdef'
    assert {p['msg']['header']['stamp']['nanosec'] for p in preds} == {0, 100000000, 200000000}
    assert marks[0]['attachment'] is None and marks[0]['msg'] == {'markers': []}
    tokens = graph_proc.stdout.split()
    kinds = sorted(t.split('/')[5] for t in tokens if t.endswith('test_tracker') or '/test_tracker/' in t)
    assert kinds == ['MP', 'MP', 'MS', 'MS', 'NN'], graph_proc.stdout
    assert any(t.endswith('/%neurosym%markers/visualization_msgs::msg::dds_::MarkerArray_/'
                          + REF[rn.MARKERS] + '/::,10:,:,:,,') for t in tokens)
