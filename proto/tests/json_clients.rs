//! JSON written by hand, the way a Python planner writes it, decodes; and the JSON the
//! server writes has the shape the README shows.

#![allow(clippy::unwrap_used)] // tests may unwrap

mod common;

use neurosym_proto::*;
use serde_json::json;

fn decode<T: Message>(text: &str) -> T {
    Codec::Json
        .decode(text.as_bytes(), &DecodeLimits::default())
        .unwrap()
}

#[test]
fn minimal_python_snapshot_decodes_with_defaults() {
    let snap: Snapshot = decode(
        r#"{"request_id": "r1", "stamp": 12.0, "frame_id": "map",
            "agents": [{"id": "a", "history": [{"t": 0.0, "x": 1.0, "y": 2.0}]}]}"#,
    );
    assert_eq!(snap.version, 1);
    assert_eq!(snap.request_id, "r1");
    assert_eq!(snap.stamp, 12.0);
    assert_eq!(snap.agents.len(), 1);
    assert_eq!(snap.agents[0].kind, AgentKind::Pedestrian);
    assert_eq!(
        snap.agents[0].history,
        vec![StampedPoint {
            t: 0.0,
            x: 1.0,
            y: 2.0
        }]
    );
    assert!(snap.static_objects.is_empty());
    assert_eq!(snap.options, PredictOptions::default());
}

#[test]
fn full_python_snapshot_decodes() {
    let snap: Snapshot = decode(
        r#"{
          "version": 1, "request_id": "r2", "stamp": 12, "frame_id": "map",
          "agents": [
            {"id": "a", "kind": "pedestrian", "history": [{"t": 11.6, "x": 1, "y": 2}, {"t": 12.0, "x": 1.5, "y": 2}]},
            {"id": "me", "kind": "robot", "history": []},
            {"id": "c", "kind": "cyclist", "history": []}
          ],
          "static_objects": [{"id": "door", "x": 3.0, "y": 4.0}],
          "options": {"horizon": {"seconds": 4.8}, "samples": 20, "seed": 42,
                      "agents": ["a"], "include_interactions": true},
          "comment": "unknown fields are ignored"
        }"#,
    );
    assert_eq!(
        snap.stamp, 12.0,
        "integers are accepted where floats are expected"
    );
    assert_eq!(snap.agents[1].kind, AgentKind::Robot);
    assert_eq!(
        snap.agents[2].kind,
        AgentKind::Other,
        "unknown kinds read as other"
    );
    assert_eq!(snap.options.horizon, Some(Horizon::Seconds(4.8)));
    assert_eq!(snap.options.samples, Some(20));
    assert_eq!(snap.options.seed, Some(42));
    assert_eq!(snap.options.agents, Some(vec!["a".to_string()]));
    assert!(snap.options.include_interactions);
}

#[test]
fn partial_options_and_nulls_decode() {
    let snap: Snapshot = decode(
        r#"{"request_id": "r3", "stamp": 1.0, "frame_id": "odom", "agents": [],
            "options": {"horizon": {"steps": 12}, "samples": null}}"#,
    );
    assert_eq!(snap.options.horizon, Some(Horizon::Steps(12)));
    assert_eq!(snap.options.samples, None);
    assert!(!snap.options.include_interactions);
}

#[test]
fn unknown_kind_decodes_as_other_in_bincode_too() {
    // In bincode a kind is its variant index; `other` is the catch-all there as well.
    let mut bytes = Codec::Bincode.encode(&AgentKind::Robot).unwrap();
    assert_eq!(bytes, vec![1]);
    bytes[0] = 9;
    let kind: AgentKind = Codec::Bincode
        .decode_unversioned(&bytes, &DecodeLimits::default())
        .unwrap();
    assert_eq!(kind, AgentKind::Other);
}

#[test]
fn snapshot_json_shape_is_as_documented() {
    let value = serde_json::to_value(common::snapshot()).unwrap();
    assert_eq!(value["version"], 1);
    assert_eq!(value["agents"][3]["kind"], "robot");
    assert_eq!(value["options"]["horizon"], json!({"seconds": 4.8}));
    let steps = serde_json::to_value(Horizon::Steps(12)).unwrap();
    assert_eq!(steps, json!({"steps": 12}));
}

#[test]
fn forecast_json_shape_is_as_documented() {
    let value = serde_json::to_value(common::forecast()).unwrap();
    let sample = &value["agents"][0]["samples"][0];
    assert_eq!(sample.as_array().unwrap().len(), 12);
    assert!((sample[0][0].as_f64().unwrap() - 3.84).abs() < 1e-9);
    assert_eq!(sample[0][1], 1.0);
    assert_eq!(
        value["model"],
        json!({"name": "neurosym-sgan", "version": "2025.06.1"})
    );
    assert_eq!(value["interactions"]["pairs"][0]["states"][0], "-0+0");
    assert_eq!(value["warnings"][0]["code"], "short_history");
    assert_eq!(value["timings"]["batch_size"], 4);

    let mut bare = common::forecast();
    bare.interactions = None;
    let value = serde_json::to_value(bare).unwrap();
    assert!(
        value["interactions"].is_null(),
        "absent interactions are written as null"
    );
}

#[test]
fn error_reply_json_shape_is_as_documented() {
    let value = serde_json::to_value(common::error_reply()).unwrap();
    assert_eq!(
        value,
        json!({"version": 1, "request_id": "req-0042", "code": "bad_request",
               "message": "scene has 300 agents; the limit max_agents is 256"})
    );
    let reply: ErrorReply = decode(r#"{"code": "shutting_down", "message": "draining"}"#);
    assert_eq!(reply.code, ErrorCode::ShuttingDown);
    assert_eq!(reply.request_id, "");
    assert!(reply.code.is_retryable());
    assert!(!ErrorCode::BadRequest.is_retryable());
}

#[test]
fn control_json_shape_is_as_documented() {
    let stats = serde_json::to_value(common::stats()).unwrap();
    assert_eq!(stats["batch_size_hist"][1], json!([2, 1000]));
    assert_eq!(stats["requests"]["overloaded"], 25);
    let health = serde_json::to_value(common::health()).unwrap();
    assert_eq!(health["status"], "degraded");
    let models = serde_json::to_value(common::model_list()).unwrap();
    assert_eq!(models["models"][0]["manifest"]["qtc"]["calculus"], "QTC_C");
    assert!(models["models"][1]["file"].is_null());
}
