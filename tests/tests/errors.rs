//! Bad input of every kind gets the right error code, in the request's codec, while a
//! concurrent stream of good queries keeps succeeding.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use neurosym_e2e::{crowd, start_server, test_config, walker};
use neurosym_proto::{Codec, ErrorCode, Horizon, Snapshot, StaticObject, keys};

type TestResult = anyhow::Result<()>;

struct Case {
    name: &'static str,
    key: String,
    payload: Vec<u8>,
    codec: Codec,
    code: ErrorCode,
    says: &'static str,
    request_id: &'static str,
}

fn case(
    name: &'static str,
    s: &Snapshot,
    codec: Codec,
    code: ErrorCode,
    says: &'static str,
) -> anyhow::Result<Case> {
    Ok(Case {
        name,
        key: keys::predict("cv"),
        payload: codec.encode(s)?,
        codec,
        code,
        says,
        request_id: "bad",
    })
}

fn raw(
    name: &'static str,
    payload: &[u8],
    codec: Codec,
    code: ErrorCode,
    says: &'static str,
) -> Case {
    Case {
        name,
        key: keys::predict("cv"),
        payload: payload.to_vec(),
        codec,
        code,
        says,
        request_id: "",
    }
}

fn bad() -> Snapshot {
    crowd("bad", 2)
}

fn cases() -> anyhow::Result<Vec<Case>> {
    use Codec::{Bincode, Json};
    use ErrorCode::{BadRequest, PayloadTooLarge, UnknownModel, UnsupportedVersion};
    let mut out = vec![
        raw(
            "malformed json",
            b"{\"request_id\": ",
            Json,
            BadRequest,
            "invalid JSON",
        ),
        raw(
            "json of the wrong shape",
            b"{\"request_id\": 5}",
            Json,
            BadRequest,
            "invalid JSON",
        ),
        raw(
            "malformed bincode",
            &[1, 200, 200, 200, 200, 200, 7],
            Bincode,
            BadRequest,
            "bincode",
        ),
        raw("empty payload", b"", Bincode, BadRequest, "bincode"),
        raw(
            "json version 2",
            br#"{"version": 2, "request_id": "x", "stamp": 1.0, "frame_id": "m", "agents": []}"#,
            Json,
            UnsupportedVersion,
            "version 2",
        ),
    ];
    let mut s = bad();
    s.agents[0].history[3].x = f64::NAN;
    out.push(case(
        "NaN position via bincode",
        &s,
        Bincode,
        BadRequest,
        "non-finite",
    )?);
    let mut s = bad();
    s.stamp = f64::INFINITY;
    out.push(case(
        "infinite stamp via bincode",
        &s,
        Bincode,
        BadRequest,
        "stamp",
    )?);
    let mut s = bad();
    s.static_objects = vec![StaticObject {
        id: "door".into(),
        x: f64::NAN,
        y: 0.0,
    }];
    out.push(case(
        "NaN static object",
        &s,
        Bincode,
        BadRequest,
        "static_objects[0].x",
    )?);
    let mut s = bad();
    s.agents[1].history.swap(2, 3);
    out.push(case(
        "unsorted timestamps",
        &s,
        Json,
        BadRequest,
        "not sorted",
    )?);
    let mut s = bad();
    s.agents[1].history[4].t = s.agents[1].history[3].t;
    out.push(case(
        "duplicate timestamps",
        &s,
        Json,
        BadRequest,
        "duplicate time stamp",
    )?);
    let mut s = bad();
    s.agents[1].id = s.agents[0].id.clone();
    out.push(case(
        "duplicate agent ids",
        &s,
        Bincode,
        BadRequest,
        "appears more than once",
    )?);
    let mut s = bad();
    s.agents[0].id.clear();
    out.push(case("empty agent id", &s, Json, BadRequest, "empty id")?);
    let mut s = bad();
    s.agents[0].history.clear();
    out.push(case(
        "empty history",
        &s,
        Json,
        BadRequest,
        "history is empty",
    )?);
    let mut s = bad();
    s.stamp += 30.0;
    out.push(case("stale history", &s, Json, BadRequest, "stale")?);
    let mut s = bad();
    s.version = 7;
    let mut c = case(
        "bincode version 7",
        &s,
        Bincode,
        UnsupportedVersion,
        "version 7",
    )?;
    c.request_id = "";
    out.push(c);
    let mut c = case(
        "unknown model",
        &bad(),
        Json,
        UnknownModel,
        "no model named `nope`",
    )?;
    c.key = keys::predict("nope");
    c.request_id = "";
    out.push(c);
    let mut c = case("wildcard key", &bad(), Json, BadRequest, "names no model")?;
    c.key = keys::PREDICT_ANY.to_string();
    c.request_id = "";
    out.push(c);
    // Each limit (test_config below: 4 agents, 16 points, 2 objects, 8 samples, 20 steps).
    let s = crowd("bad", 5);
    out.push(case(
        "too many agents",
        &s,
        Json,
        BadRequest,
        "the limit max_agents is 4",
    )?);
    let mut s = bad();
    s.agents[0] = walker("p0", [0.0, 0.0], [1.0, 0.0], 17, 0.1, 10.0);
    out.push(case(
        "too many history points",
        &s,
        Bincode,
        BadRequest,
        "the limit max_history_points is 16",
    )?);
    let mut s = bad();
    s.static_objects = (0..3)
        .map(|i| StaticObject {
            id: format!("o{i}"),
            x: 0.0,
            y: 0.0,
        })
        .collect();
    out.push(case(
        "too many static objects",
        &s,
        Json,
        BadRequest,
        "the limit max_static_objects is 2",
    )?);
    let mut s = bad();
    s.options.samples = Some(9);
    out.push(case(
        "too many samples",
        &s,
        Json,
        BadRequest,
        "the limit max_samples is 8",
    )?);
    let mut s = bad();
    s.options.samples = Some(0);
    out.push(case(
        "zero samples",
        &s,
        Json,
        BadRequest,
        "options.samples",
    )?);
    let mut s = bad();
    s.options.horizon = Some(Horizon::Steps(21));
    out.push(case(
        "horizon over the limit",
        &s,
        Bincode,
        BadRequest,
        "the limit max_horizon_steps is 20",
    )?);
    let mut s = bad();
    s.options.horizon = Some(Horizon::Seconds(100.0));
    out.push(case(
        "horizon in seconds over the limit",
        &s,
        Json,
        BadRequest,
        "max_horizon_steps",
    )?);
    let mut s = bad();
    s.options.horizon = Some(Horizon::Steps(13));
    out.push(case(
        "horizon over the model's",
        &s,
        Json,
        BadRequest,
        "model `cv` serves (12 steps)",
    )?);
    let mut s = bad();
    s.options.horizon = Some(Horizon::Seconds(-1.0));
    out.push(case(
        "negative horizon",
        &s,
        Json,
        BadRequest,
        "options.horizon",
    )?);
    let mut s = bad();
    s.request_id = "x".repeat(70_000);
    let mut c = case(
        "oversized payload",
        &s,
        Json,
        PayloadTooLarge,
        "over the limit of 65536 bytes",
    )?;
    c.request_id = "";
    out.push(c);
    let mut trailing = Codec::Bincode.encode(&bad())?;
    trailing.extend_from_slice(&[0, 0, 0]);
    out.push(raw(
        "bincode with trailing bytes",
        &trailing,
        Bincode,
        BadRequest,
        "left over",
    ));
    Ok(out)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_its_error_code_while_good_queries_succeed() -> TestResult {
    let dir = tempfile::tempdir()?;
    let mut cfg = test_config(dir.path());
    cfg.limits.max_payload_bytes = 64 << 10;
    cfg.limits.max_agents = 4;
    cfg.limits.max_history_points = 16;
    cfg.limits.max_static_objects = 2;
    cfg.limits.max_samples = 8;
    cfg.limits.max_horizon_steps = 20;
    cfg.default_samples = 4;
    let server = Arc::new(start_server(cfg).await?);

    let stop = Arc::new(AtomicBool::new(false));
    let good = {
        let (server, stop) = (server.clone(), stop.clone());
        tokio::spawn(async move {
            let mut answered = 0u32;
            while !stop.load(Ordering::Relaxed) {
                let f = server.predict("cv", &crowd("good", 3), Codec::Json).await?;
                f.map_err(|e| anyhow::anyhow!("a good query failed: {e}"))?;
                answered += 1;
            }
            anyhow::Ok(answered)
        })
    };
    let mut failures = Vec::new();
    for c in cases()? {
        let reply = server
            .predict_raw(&c.key, c.payload.clone(), c.codec.encoding())
            .await?;
        match neurosym_e2e::decode_reply(reply, c.codec)? {
            Ok(f) => failures.push(format!("{}: answered a forecast {f:?}", c.name)),
            Err(e) => {
                if e.code != c.code || !e.message.contains(c.says) || e.request_id != c.request_id {
                    failures.push(format!(
                        "{}: got {:?} {:?} for {:?} (want {:?}, {:?})",
                        c.name, e.code, e.message, e.request_id, c.code, c.says
                    ));
                }
            }
        }
    }
    stop.store(true, Ordering::Relaxed);
    let answered = neurosym_e2e::within("the good queries", good).await???;
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(answered >= 1);
    let stats = server.stats().await?;
    assert_eq!(stats.requests.ok, u64::from(answered));
    assert_eq!(stats.requests.internal, 0);
    Arc::into_inner(server)
        .expect("the load task is done")
        .stop()
        .await
}
