//! The shipped DA-RNN models (`models/*darnn-cafe-h*.safetensors`, docs/darnn.md §7) served over
//! zenoh: a snapshot with people and `static_objects` gets a forecast from each; the K samples of a
//! DA-RNN are identical (it is deterministic); the static objects are inputs (moving them moves the
//! forecast of a person beside them).

use std::path::PathBuf;

use neurosym_e2e::{install_reference, start_server, test_config, walker};
use neurosym_proto::{Codec, Forecast, Horizon, Snapshot, StaticObject};

type TestResult = anyhow::Result<()>;

/// The shipped DA-RNN model files and their horizons.
const SHIPPED: [(&str, usize); 4] = [
    ("darnn-cafe-h8", 8),
    ("neurosym-darnn-cafe-h8", 8),
    ("darnn-cafe-h13", 13),
    ("neurosym-darnn-cafe-h13", 13),
];

fn shipped(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(format!("{name}.safetensors"))
}

/// Three people near the café's order point (robot frame, metres; 5 points at the model's 0.4 s),
/// one of them walking, and two static objects.
fn cafe_snapshot(objects: &[[f64; 2]], horizon: usize) -> Snapshot {
    let agents = vec![
        walker("walker", [-3.0, 1.0], [0.8, 0.2], 5, 0.4, 20.0),
        walker("seated", [-1.0, 2.5], [0.0, 0.0], 5, 0.4, 20.0),
        walker("slow", [0.5, 0.5], [-0.2, 0.1], 5, 0.4, 20.0),
    ];
    let mut s = Snapshot::new("r-darnn", 20.0, "robot", agents);
    s.static_objects = objects
        .iter()
        .enumerate()
        .map(|(i, p)| StaticObject {
            id: format!("o{i}"),
            x: p[0],
            y: p[1],
        })
        .collect();
    s.options.samples = Some(3);
    s.options.seed = Some(1);
    s.options.horizon = Some(Horizon::Steps(horizon as u32));
    s
}

fn ok(reply: Result<Forecast, neurosym_proto::ErrorReply>) -> anyhow::Result<Forecast> {
    reply.map_err(|e| anyhow::anyhow!("expected a forecast, got {e}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shipped_darnn_models_forecast_a_snapshot_with_static_objects() -> TestResult {
    let dir = tempfile::tempdir()?;
    for (name, _) in SHIPPED {
        install_reference(dir.path(), name, &shipped(name))?;
    }
    let server = start_server(test_config(dir.path())).await?;
    let objects = [[-2.0, 1.5], [1.0, 3.0]];
    for (name, h) in SHIPPED {
        for codec in [Codec::Json, Codec::Bincode] {
            let f = ok(server
                .predict(name, &cafe_snapshot(&objects, h), codec)
                .await?)?;
            assert_eq!(f.model.name, name);
            assert_eq!((f.horizon as usize, f.agents.len()), (h, 3));
            for a in &f.agents {
                assert_eq!(a.samples.len(), 3, "{name} {}", a.id);
                // Deterministic: the K samples are the same trajectory.
                assert!(a.samples.iter().all(|s| s == &a.samples[0]));
                let last = cafe_snapshot(&objects, h)
                    .agents
                    .iter()
                    .find(|t| t.id == a.id)
                    .and_then(|t| t.history.last().copied())
                    .ok_or_else(|| anyhow::anyhow!("unknown agent {}", a.id))?;
                for p in &a.samples[0] {
                    assert!(p.iter().all(|v| v.is_finite()));
                    // Plausible: nobody moves 10 m in 5.2 s.
                    assert!((p[0] - last.x).hypot(p[1] - last.y) < 10.0, "{name}: {p:?}");
                }
            }
        }
        // The objects are inputs: moving them changes the forecast.
        let moved = ok(server
            .predict(
                name,
                &cafe_snapshot(&[[-1.5, 0.5], [0.0, 2.0]], h),
                Codec::Json,
            )
            .await?)?;
        let here = ok(server
            .predict(name, &cafe_snapshot(&objects, h), Codec::Json)
            .await?)?;
        assert_ne!(moved.agents, here.agents, "{name} ignores static_objects");
    }
    server.stop().await
}
