//! The ROS 2 interface against an independent rmw_zenoh node: `tests/ros2/rmw_node.py` (rosbags
//! for CDR and type hashes, eclipse-zenoh for the transport and the attachment, nothing shared
//! with the server) publishes tracked people as a ROS 2 node would and decodes what comes back.

use std::collections::HashMap;

use neurosym_client::cli::stream::replay_frames;
use neurosym_e2e::python::{ensure_modules, python};
use neurosym_e2e::{TestServer, replay_tracks, sgan_server, test_config, within, zara1_test_rows};
use neurosym_proto::{Codec, Forecast, Observation, Snapshot};
use neurosym_ros2::RosType;
use neurosym_ros2::msg::builtin::Time;
use neurosym_ros2::msg::people::People;
use neurosym_ros2::msg::perception::Uuid;
use neurosym_ros2::msg::predicted::PredictedObjects;
use neurosym_ros2::msg::tracked::TrackedObjects;
use neurosym_ros2::msg::visualization::MarkerArray;
use neurosym_server::ServeConfig;
use serde_json::{Value, json};

type TestResult = anyhow::Result<()>;

const CLIENT: &str = "tests/ros2/rmw_node.py";
const REQUIREMENTS: &str = "tests/ros2/requirements.txt";

/// Runs the client's subcommand `args` against `server`; its stdout lines as JSON, and its
/// stderr.
async fn client(server: &TestServer, args: &[&str]) -> anyhow::Result<(Vec<Value>, String)> {
    ensure_modules("rosbags, zenoh", REQUIREMENTS).await?;
    let mut argv: Vec<String> = vec![CLIENT.into(), args[0].into()];
    argv.extend(["--connect".into(), server.endpoint.clone()]);
    argv.extend(args[1..].iter().map(|s| s.to_string()));
    let out = within("the ROS 2 client", python(argv)).await??;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    anyhow::ensure!(out.status.success(), "the client failed: {stderr}");
    let lines = String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()?;
    Ok((lines, stderr))
}

/// A server with the released SGAN (ZARA1) as `zara1` and the ROS 2 interface on.
async fn ros2_server(
    tweak: impl FnOnce(&mut ServeConfig),
) -> anyhow::Result<(TestServer, tempfile::TempDir)> {
    sgan_server(|cfg| {
        cfg.ros2.enabled = true;
        cfg.ros2.model = "zara1".into();
        cfg.ros2.paths = 3;
        cfg.ros2.seed = Some(7);
        tweak(cfg);
    })
    .await
}

/// A message stamp as the server reads it back: nanoseconds on the wire.
fn wire_stamp(stamp: f64) -> f64 {
    let ns = (stamp * 1e9).round() as i64;
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
    .seconds()
}

/// The client's frames (JSON) for `frames`, as `kind` messages (`tracked` ids are UUID hex).
fn frames_json(frames: &[Observation], kind: &str) -> String {
    let json: Vec<Value> = frames
        .iter()
        .map(|f| {
            let objects: Vec<Value> = f
                .agents
                .iter()
                .map(|a| json!({"id": a.id, "x": a.x, "y": a.y}))
                .collect();
            json!({"stamp": f.stamp, "frame_id": f.frame_id, "type": kind, "objects": objects})
        })
        .collect();
    Value::Array(json).to_string()
}

/// Publishes `frames` (the client's JSON) with `rmw_node.py run` and `extra` flags; what came back.
async fn replay(server: &TestServer, frames: &str, extra: &[&str]) -> anyhow::Result<Vec<Value>> {
    let file = tempfile::NamedTempFile::new()?;
    std::fs::write(file.path(), frames)?;
    let path = file.path().to_string_lossy().into_owned();
    let mut args = vec!["run", "--frames", &path];
    args.extend_from_slice(extra);
    Ok(client(server, &args).await?.0)
}

/// The predict snapshot of frame `i`'s history (every point of frames `0..=i`).
fn window(frames: &[Observation], i: usize) -> Snapshot {
    let now = &frames[i];
    let agents = replay_tracks(frames, i, wire_stamp);
    let mut s = Snapshot::new("window", wire_stamp(now.stamp), &now.frame_id, agents);
    s.options.modes = Some(3);
    s.options.seed = Some(7);
    s
}

fn of_type<'a>(lines: &'a [Value], kind: &str) -> Vec<&'a Value> {
    lines.iter().filter(|l| l["type"] == kind).collect()
}

/// Checks one received `PredictedObjects` against the predict answer of the same points.
fn assert_same_paths(msg: &Value, asked: &Forecast, frame: usize) {
    let objects = msg["objects"].as_array().unwrap();
    assert_eq!(objects.len(), asked.agents.len(), "frame {frame}");
    for (object, agent) in objects.iter().zip(&asked.agents) {
        assert_eq!(object["object_id"]["uuid"], agent.id, "frame {frame}");
        let paths = object["kinematics"]["predicted_paths"].as_array().unwrap();
        assert_eq!(paths.len(), agent.modes.len(), "frame {frame}");
        for (path, mode) in paths.iter().zip(&agent.modes) {
            assert_eq!(
                path["confidence"].as_f64().unwrap() as f32,
                mode.confidence as f32
            );
            let poses = path["path"].as_array().unwrap();
            assert_eq!(
                poses.len(),
                mode.path.len() + 1,
                "the path starts at the person"
            );
            for (pose, point) in poses[1..].iter().zip(&mode.path) {
                let p = &pose["position"];
                assert_eq!([p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap()], *point);
            }
            assert_eq!(path["time_step"], json!({"sec": 0, "nanosec": 400_000_000}));
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_independent_client_computes_the_type_hashes_the_keys_carry() -> TestResult {
    ensure_modules("rosbags, zenoh", REQUIREMENTS).await?;
    let out = python(vec![CLIENT.into(), "hashes".into()]).await?;
    anyhow::ensure!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let hashes: HashMap<String, String> = serde_json::from_slice(&out.stdout)?;
    for (name, hash) in [
        (TrackedObjects::NAME, TrackedObjects::HASH),
        (People::NAME, People::HASH),
        (PredictedObjects::NAME, PredictedObjects::HASH),
        (MarkerArray::NAME, MarkerArray::HASH),
    ] {
        assert_eq!(hashes.get(name).map(String::as_str), Some(hash), "{name}");
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_test_sequence_gets_the_predict_answer_as_predicted_paths() -> TestResult {
    let (server, _dir) = ros2_server(|c| {
        c.stream.history_s = 100.0;
        c.stream.agent_timeout_s = 100.0;
    })
    .await?;
    let mut frames = replay_frames(
        &zara1_test_rows()?,
        25.0,
        None,
        Some(12),
        "zara1",
        &Default::default(),
    );
    for f in &mut frames {
        for a in &mut f.agents {
            a.id = format!("{:032x}", a.id.parse::<u64>()?);
        }
    }
    let extra = ["--expect", "24", "--linger-s", "10"];
    let lines = replay(&server, &frames_json(&frames, "tracked"), &extra).await?;
    let predicted = of_type(&lines, "PredictedObjects");
    let markers = of_type(&lines, "MarkerArray");
    assert_eq!((predicted.len(), markers.len()), (12, 12));
    let gid = &predicted[0]["attachment"]["gid"];
    for (i, line) in predicted.iter().enumerate() {
        let msg = &line["msg"];
        let at = &line["attachment"];
        assert_eq!(at["seq"], json!(i + 1), "sequence numbers count from 1");
        assert_eq!(&at["gid"], gid);
        assert_eq!(msg["header"]["frame_id"], frames[i].frame_id);
        let stamp = &msg["header"]["stamp"];
        let sent = wire_stamp(frames[i].stamp);
        let got = Time {
            sec: stamp["sec"].as_i64().unwrap() as i32,
            nanosec: stamp["nanosec"].as_u64().unwrap() as u32,
        };
        assert_eq!(got.seconds(), sent, "the input's stamp");
        let asked = server
            .predict("zara1", &window(&frames, i), Codec::Bincode)
            .await?
            .map_err(|e| anyhow::anyhow!("frame {i}: {e}"))?;
        assert_same_paths(msg, &asked, i);
        let strips = markers[i]["msg"]["markers"].as_array().unwrap();
        let paths: usize = asked.agents.iter().map(|a| a.modes.len()).sum();
        assert_eq!(strips.len(), paths, "a line strip per path");
        assert!(
            strips
                .iter()
                .all(|m| m["type"] == 4 && m["lifetime"]["nanosec"] == 500_000_000)
        );
    }
    let s = server.stats().await?.ros2;
    assert!(s.enabled);
    assert_eq!((s.messages.received, s.messages.accepted), (12, 12));
    assert_eq!(
        (s.forecasts.ok, s.forecasts_dropped, s.latency_us.count),
        (12, 0, 12)
    );
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn people_on_humble_keys_and_the_node_in_the_ros_graph() -> TestResult {
    let (server, _dir) = ros2_server(|c| {
        c.ros2.distro = neurosym_ros2::Distro::Humble;
        c.ros2.domain_id = 3;
        c.ros2.namespace = "/robot1".into();
        c.ros2.people_topic = "people".into();
        c.ros2.tracked_objects_topic = String::new();
    })
    .await?;
    ensure_modules("rosbags, zenoh", REQUIREMENTS).await?;
    let out = python(vec![
        CLIENT.into(),
        "graph".into(),
        "--connect".into(),
        server.endpoint.clone(),
        "--domain".into(),
        "3".into(),
    ])
    .await?;
    let tokens = String::from_utf8_lossy(&out.stdout).into_owned();
    let zid = &server.zid;
    let root = format!("@ros2_lv/3/{zid}/0");
    for want in [
        format!("{root}/0/NN/%/%robot1/neurosym"),
        format!(
            "{root}/1/MS/%/%robot1/neurosym/%robot1%people/people_msgs::msg::dds_::People_/TypeHashNotSupported/::,10:,:,:,,"
        ),
        format!(
            "{root}/2/MP/%/%robot1/neurosym/%neurosym%predicted_objects/autoware_perception_msgs::msg::dds_::PredictedObjects_/TypeHashNotSupported/::,10:,:,:,,"
        ),
        format!(
            "{root}/3/MP/%/%robot1/neurosym/%neurosym%markers/visualization_msgs::msg::dds_::MarkerArray_/TypeHashNotSupported/::,10:,:,:,,"
        ),
    ] {
        assert!(tokens.lines().any(|l| l == want), "{want} not in\n{tokens}");
    }
    let frames: Vec<Observation> = (0..6)
        .map(|i| {
            let t = f64::from(i);
            serde_json::from_value(json!({
                "stamp": 100.0 + 0.4 * t, "frame_id": "odom",
                "agents": [{"id": "alice", "x": 0.5 * t, "y": 0.0}, {"id": "bob", "x": 5.0, "y": 0.4 * t}]
            }))
            .unwrap()
        })
        .collect();
    let extra = [
        "--expect",
        "12",
        "--distro",
        "humble",
        "--domain",
        "3",
        "--namespace",
        "/robot1",
        "--people-topic",
        "people",
        "--linger-s",
        "10",
    ];
    let lines = replay(&server, &frames_json(&frames, "people"), &extra).await?;
    let predicted = of_type(&lines, "PredictedObjects");
    assert_eq!(predicted.len(), 6);
    assert!(
        predicted[0]["key"]
            .as_str()
            .unwrap()
            .ends_with("/TypeHashNotSupported")
    );
    let last = &predicted[5]["msg"];
    let objects = last["objects"].as_array().unwrap();
    let hex = |name: &str| Uuid::from_name(name).hex();
    assert_eq!(objects[0]["object_id"]["uuid"], hex("alice"));
    assert_eq!(objects[1]["object_id"]["uuid"], hex("bob"));
    for object in objects {
        let paths = object["kinematics"]["predicted_paths"].as_array().unwrap();
        assert!((1..=3).contains(&paths.len()));
        let total: f64 = paths
            .iter()
            .map(|p| p["confidence"].as_f64().unwrap())
            .sum();
        assert!((total - 1.0).abs() < 1e-5, "confidences sum to 1: {total}");
        assert_eq!(object["classification"][0]["label"], 7);
    }
    server.stop().await
}

/// A `tracked` frame with `objects` written by hand (JSON `NaN` is what Python's reader takes).
fn tracked_frame(stamp: f64, frame_id: &str, objects: &[(&str, &str, u8)]) -> String {
    let objects: Vec<String> = objects
        .iter()
        .map(|(id, x, label)| format!(r#"{{"id": "{id}", "x": {x}, "y": 0.0, "label": {label}}}"#))
        .collect();
    format!(
        r#"{{"stamp": {stamp}, "frame_id": "{frame_id}", "type": "tracked", "objects": [{}]}}"#,
        objects.join(", ")
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_counted_and_never_stalls_the_service() -> TestResult {
    let (server, _dir) = ros2_server(|c| c.ros2.model = "cv".into()).await?;
    let (a, d) = ("a".repeat(32), "d".repeat(32));
    let frames = [
        // A pedestrian, a car (ignored), an undefined label, a NaN position, A again.
        tracked_frame(
            10.0,
            "map",
            &[
                (&a, "0.0", 7),
                (&"b".repeat(32), "1.0", 1),
                (&"c".repeat(32), "2.0", 42),
                (&d, "NaN", 7),
                (&a, "0.1", 7),
            ],
        ),
        tracked_frame(10.4, "map", &[(&a, "0.4", 7)]),
        // Backwards in time.
        tracked_frame(10.2, "map", &[(&a, "0.2", 7)]),
        // A's id reused by someone 9 m away: a new history.
        tracked_frame(10.8, "map", &[(&a, "9.0", 7)]),
        // Another frame.
        tracked_frame(11.2, "base_link", &[(&a, "9.4", 7)]),
    ];
    let extra = ["--expect", "6", "--linger-s", "5"];
    let lines = replay(&server, &format!("[{}]", frames.join(",\n")), &extra).await?;
    let predicted = of_type(&lines, "PredictedObjects");
    assert_eq!(predicted.len(), 3, "frames 0, 1 and 3 are forecast");
    for p in &predicted {
        let objects = p["msg"]["objects"].as_array().unwrap();
        assert_eq!(objects.len(), 1);
        assert_eq!(objects[0]["object_id"]["uuid"], a.as_str());
    }
    // Not CDR on the tracked topic; a std_msgs/String on the people topic.
    let tracked = neurosym_ros2::key::topic_key::<TrackedObjects>(
        0,
        "/perception/object_recognition/tracking/objects",
        neurosym_ros2::Distro::Jazzy,
    );
    let wrong = "0/people/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
    for (key, hex) in [
        (tracked.as_str(), "0001000007"),
        (wrong, "000100000300000068690000"),
    ] {
        client(
            &server,
            &["raw", "--key", key, "--hex", hex, "--settle-s", "0.5"],
        )
        .await?;
    }
    let s = neurosym_e2e::eventually("the bad input counted", || async {
        let s = server.stats().await?.ros2;
        Ok((s.messages.received == 7).then_some(s))
    })
    .await?;
    let m = s.messages;
    assert_eq!(
        (
            m.accepted,
            m.bad_cdr,
            m.wrong_type,
            m.out_of_order,
            m.frame_changed
        ),
        (3, 1, 1, 1, 1)
    );
    let o = s.objects;
    assert_eq!(
        (
            o.taken,
            o.ignored,
            o.unknown_label,
            o.bad_value,
            o.restarted
        ),
        (3, 1, 1, 2, 1)
    );
    assert_eq!(s.forecasts.ok, 3);
    // Predict still answers, and /metrics-style counters name every cause.
    let scene = neurosym_e2e::crowd("after-bad-input", 3);
    server
        .predict("cv", &scene, Codec::Json)
        .await?
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_flood_is_bounded_and_every_message_is_accounted_for() -> TestResult {
    let (server, _dir) = ros2_server(|c| {
        c.ros2.model = "cv".into();
        c.stream.inbox_capacity = std::num::NonZeroUsize::new(2).unwrap();
    })
    .await?;
    let frames: Vec<Observation> = (0..400)
        .map(|i| {
            let t = f64::from(i);
            serde_json::from_value(json!({
                "stamp": 0.05 * t, "frame_id": "map",
                "agents": (0..20).map(|k| json!({"id": format!("p{k}"), "x": 0.05 * t, "y": f64::from(k)})).collect::<Vec<_>>()
            }))
            .unwrap()
        })
        .collect();
    let frames = frames_json(&frames, "people");
    let flood = replay(&server, &frames, &["--rate-hz", "0", "--linger-s", "3"]);
    let scene = neurosym_e2e::crowd("during-the-flood", 5);
    let (flooded, asked) = tokio::join!(flood, server.predict("cv", &scene, Codec::Json));
    let lines = flooded?;
    asked?.map_err(|e| anyhow::anyhow!("predict during the flood: {e}"))?;
    let s = server.stats().await?.ros2;
    let m = s.messages;
    // Published as fast as Python can, with zenoh's default congestion control (drop, as a ROS
    // keep-last publisher): the transport drops some before the server sees them, more on a
    // starved machine (292 of 400 arrived once at load average 10); every one that arrived is
    // accounted for.
    assert!(m.received >= 200, "most messages arrive: {m:?}");
    assert_eq!(m.accepted + m.dropped + m.elsewhere, m.received, "{m:?}");
    // Every accepted message was forecast, superseded by a newer one, or failed by code.
    let f = s.forecasts;
    assert_eq!(f.total() + s.forecasts_dropped, m.accepted, "{s:?}");
    // Keep-last publishers drop under congestion too (rmw_zenoh's rule), so the flooding client
    // may miss a few of what was published.
    let got = of_type(&lines, "PredictedObjects").len() as u64;
    assert!(
        got >= 1 && got <= f.ok,
        "received {got} of {} published",
        f.ok
    );
    server.stop().await
}

/// Two replicas with the ROS 2 interface that see each other: the input topic has one owner, so
/// each message is forecast once and the robot gets one `PredictedObjects` per message, not two;
/// the other replica counts the messages as `elsewhere`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_replicas_answer_each_message_once() -> TestResult {
    let (a, dir) = ros2_server(|c| c.ros2.model = "cv".into()).await?;
    let mut cfg = test_config(dir.path());
    cfg.ros2.enabled = true;
    cfg.ros2.model = "cv".into();
    let b =
        neurosym_e2e::start_replica(cfg, &neurosym_e2e::free_endpoint()?, &[&a.endpoint]).await?;
    tokio::time::sleep(std::time::Duration::from_millis(500)).await;
    let frames: Vec<Observation> = (0..10)
        .map(|i| {
            let t = f64::from(i);
            serde_json::from_value(json!({
                "stamp": 0.1 * t, "frame_id": "map",
                "agents": [{"id": "p", "x": 0.1 * t, "y": 0.0}]
            }))
            .unwrap()
        })
        .collect();
    let both = format!("{},{}", a.endpoint, b.endpoint);
    let mut args = vec!["run", "--rate-hz", "10", "--linger-s", "2"];
    let file = tempfile::NamedTempFile::new()?;
    std::fs::write(file.path(), frames_json(&frames, "people"))?;
    let path = file.path().to_string_lossy().into_owned();
    args.extend(["--frames", path.as_str(), "--connect", both.as_str()]);
    let (lines, _) = client(&a, &args).await?;
    let (ma, mb) = (
        a.stats().await?.ros2.messages,
        b.stats().await?.ros2.messages,
    );
    assert_eq!((ma.received, mb.received), (10, 10), "{ma:?} {mb:?}");
    assert_eq!(ma.accepted + mb.accepted, 10, "{ma:?} {mb:?}");
    assert_eq!(ma.elsewhere + mb.elsewhere, 10, "{ma:?} {mb:?}");
    let got = of_type(&lines, "PredictedObjects").len();
    assert!(
        (1..=10).contains(&got),
        "{got} PredictedObjects for 10 messages"
    );
    a.stop().await?;
    b.stop().await
}
