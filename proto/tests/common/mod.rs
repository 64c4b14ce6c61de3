//! Realistic, NaN-free example messages shared by the integration tests.

#![allow(dead_code)] // each test binary uses a different subset

use neurosym_proto::*;

/// A corridor scene: three pedestrians and the robot, 8 observed points at 0.4 s.
pub fn snapshot() -> Snapshot {
    let track = |id: &str, kind, x0: f64, y0: f64, vx: f64, vy: f64| AgentTrack {
        id: id.to_string(),
        kind,
        history: (0..8)
            .map(|i| {
                let t = 100.0 + 0.4 * f64::from(i);
                StampedPoint {
                    t,
                    x: x0 + vx * 0.4 * f64::from(i),
                    y: y0 + vy * 0.4 * f64::from(i),
                }
            })
            .collect(),
    };
    Snapshot {
        version: PROTOCOL_VERSION,
        request_id: "req-0042".to_string(),
        stamp: 102.8,
        frame_id: "map".to_string(),
        agents: vec![
            track("ped-1", AgentKind::Pedestrian, 0.0, 1.0, 1.2, 0.0),
            track("ped-2", AgentKind::Pedestrian, 10.0, 1.5, -1.1, 0.05),
            track("ped-3", AgentKind::Pedestrian, 5.0, -2.0, 0.0, 0.9),
            track("robot", AgentKind::Robot, 2.0, 0.0, 0.5, 0.0),
            track("cart", AgentKind::Other, 7.0, 3.0, 0.0, 0.0),
        ],
        static_objects: vec![
            StaticObject {
                id: "door-a".to_string(),
                x: 12.0,
                y: 0.0,
            },
            StaticObject {
                id: "counter".to_string(),
                x: 4.5,
                y: 3.25,
            },
        ],
        options: PredictOptions {
            horizon: Some(Horizon::Seconds(4.8)),
            samples: Some(20),
            seed: Some(7),
            agents: Some(vec!["ped-1".to_string(), "ped-2".to_string()]),
            include_interactions: true,
            deadline_ms: Some(150),
            modes: Some(6),
            draws: Some(200),
        },
    }
}

/// The forecast a server would send back for [`snapshot`], with 3 samples of 12 steps.
pub fn forecast() -> Forecast {
    let agent = |id: &str, x0: f64, vx: f64| AgentForecast {
        id: id.to_string(),
        samples: (0..3)
            .map(|k| {
                (0..12)
                    .map(|s| {
                        let s = f64::from(s + 1);
                        [x0 + vx * 0.4 * s, 1.0 + 0.01 * f64::from(k) * s]
                    })
                    .collect()
            })
            .collect(),
        modes: vec![PathMode {
            confidence: 1.0,
            path: (1..=12)
                .map(|s| [x0 + vx * 0.4 * f64::from(s), 1.0])
                .collect(),
        }],
    };
    Forecast {
        version: PROTOCOL_VERSION,
        request_id: "req-0042".to_string(),
        stamp: 102.8,
        frame_id: "map".to_string(),
        model: ModelRef {
            name: "neurosym-sgan".to_string(),
            version: "2025.06.1".to_string(),
        },
        time_step: 0.4,
        horizon: 12,
        agents: vec![agent("ped-1", 3.36, 1.2), agent("ped-2", 6.92, -1.1)],
        interactions: Some(Interactions {
            calculus: "QTC_C".to_string(),
            threshold: 0.01,
            agent_ids: vec!["ped-1".to_string(), "ped-2".to_string()],
            steps: 7,
            pairs: vec![
                PairInteraction {
                    ego: "ped-1".to_string(),
                    other: "ped-2".to_string(),
                    states: vec!["-0+0".to_string(); 7],
                    alpha: vec![0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55],
                },
                PairInteraction {
                    ego: "ped-2".to_string(),
                    other: "ped-1".to_string(),
                    states: vec!["--00".to_string(); 7],
                    alpha: vec![0.75, 0.7, 0.65, 0.6, 0.55, 0.5, 0.45],
                },
            ],
        }),
        warnings: vec![Warning {
            code: warning_codes::SHORT_HISTORY.to_string(),
            agent: Some("ped-3".to_string()),
            message: "3 of 8 observed points; padded by constant velocity".to_string(),
        }],
        timings: Timings {
            queue_us: 120,
            inference_us: 3400,
            total_us: 3710,
            batch_size: 4,
        },
    }
}

/// An error reply naming the limit that was broken.
pub fn error_reply() -> ErrorReply {
    ErrorReply::new(
        "req-0042",
        ErrorCode::BadRequest,
        "scene has 300 agents; the limit max_agents is 256",
    )
}

/// Two models (one built in) and one rejected file.
pub fn model_list() -> ModelList {
    ModelList::new(
        vec![
            ModelInfo {
                name: "neurosym-sgan".to_string(),
                version: "2025.06.1".to_string(),
                architecture: "neurosym-sgan".to_string(),
                file: Some("models/neurosym-sgan.safetensors".to_string()),
                loaded_at: 1_750_000_000.5,
                obs_len: 8,
                pred_len: 12,
                time_step: 0.4,
                aliases: vec!["default".to_string()],
                manifest: serde_json::json!({
                    "format": 1,
                    "architecture": {"name": "neurosym-sgan", "hidden": 64, "noise_dim": 8},
                    "qtc": {"calculus": "QTC_C", "threshold": 0.01},
                    "metrics": {"ade": 0.41, "fde": 0.83},
                    "train": {"datasets": ["eth", "hotel"], "seed": 7}
                }),
                purpose: Some("per-person modes (options.modes) and joint samples".to_string()),
            },
            ModelInfo {
                name: "cv".to_string(),
                version: "1".to_string(),
                architecture: "cv".to_string(),
                file: None,
                loaded_at: 1_749_999_990.0,
                obs_len: 2,
                pred_len: 12,
                time_step: 0.4,
                aliases: vec![],
                manifest: serde_json::Value::Null,
                purpose: Some("baseline: constant velocity (K = 1), CV-S with K > 1".to_string()),
            },
        ],
        vec![RejectedModel {
            file: "models/broken.safetensors".to_string(),
            reason: "tensor g.lstm.weight_ih_l0 has shape [256, 2], expected [256, 16]".to_string(),
            at: 1_750_000_100.25,
        }],
    )
}

/// A healthy replica.
pub fn health() -> Health {
    Health {
        version: PROTOCOL_VERSION,
        status: HealthStatus::Degraded,
        zid: "a1b2c3d4e5f60718".to_string(),
        uptime_s: 3600.5,
        models: 2,
        queue_depth: 3,
        queue_capacity: 256,
        workers: 2,
    }
}

/// Stats after an hour of traffic.
pub fn stats() -> Stats {
    let summary = |base: u64| LatencySummary {
        p50: base,
        p90: base * 2,
        p99: base * 4,
        p999: base * 8,
        max: base * 10,
        mean: base as f64 * 1.25,
        count: 10_000,
    };
    Stats {
        version: PROTOCOL_VERSION,
        zid: "a1b2c3d4e5f60718".to_string(),
        uptime_s: 3600.5,
        requests: OutcomeCounts {
            ok: 9_950,
            bad_request: 20,
            unknown_model: 5,
            overloaded: 25,
            internal: 0,
            unsupported_version: 1,
            payload_too_large: 2,
            shutting_down: 0,
            deadline_exceeded: 4,
        },
        queue_depth: 3,
        queue_capacity: 256,
        batches: 4_000,
        batch_size_hist: vec![(1, 2_000), (2, 1_000), (4, 800), (8, 200)],
        latency_us: summary(3_000),
        queue_us: summary(100),
        inference_us: summary(2_500),
        models: vec![
            ModelRef {
                name: "neurosym-sgan".to_string(),
                version: "2025.06.1".to_string(),
            },
            ModelRef {
                name: "cv".to_string(),
                version: "1".to_string(),
            },
        ],
        qtc: QtcStats {
            requests: OutcomeCounts {
                ok: 40,
                bad_request: 2,
                ..OutcomeCounts::default()
            },
            latency_us: summary(50),
        },
        streams: StreamStats {
            streams: 2,
            agents: 14,
            memory_bytes: 40_960,
            frames: FrameCounts {
                received: 1_000,
                accepted: 990,
                rejected: 4,
                dropped: 6,
                elsewhere: 0,
            },
            forecasts: OutcomeCounts {
                ok: 980,
                bad_request: 3,
                ..OutcomeCounts::default()
            },
            forecasts_dropped: 7,
            agents_expired: 30,
            streams_expired: 1,
            latency_us: summary(4_000),
        },
        ros2: Ros2Stats {
            enabled: true,
            tracks: 20,
            messages: Ros2MessageCounts {
                received: 600,
                accepted: 590,
                elsewhere: 0,
                dropped: 1,
                bad_cdr: 2,
                wrong_type: 3,
                out_of_order: 1,
                frame_changed: 1,
                limit: 2,
            },
            objects: Ros2ObjectCounts {
                taken: 11_000,
                ignored: 300,
                unknown_label: 1,
                bad_value: 2,
                restarted: 4,
            },
            forecasts: OutcomeCounts {
                ok: 585,
                ..OutcomeCounts::default()
            },
            forecasts_dropped: 5,
            latency_us: summary(3_000),
        },
        window: Some(StatsWindow {
            seconds: 57.5,
            requests: OutcomeCounts {
                ok: 580,
                deadline_exceeded: 1,
                ..OutcomeCounts::default()
            },
            batches: 240,
            latency_us: summary(2_000),
            queue_us: summary(50),
            inference_us: summary(1_500),
        }),
        model_reloads: ReloadCounts {
            ok: 12,
            error: 1,
            unloaded: 2,
        },
    }
}

/// The QTC labels of a robot and a pedestrian passing it, 3 frames.
pub fn qtc_labels() -> QtcLabels {
    QtcLabels {
        version: PROTOCOL_VERSION,
        request_id: "label-1".to_string(),
        stamp: 12.0,
        frame_id: "map".to_string(),
        time_step: 0.4,
        frames: 3,
        q12_rule: Q12::Projection,
        interactions: Interactions {
            calculus: "QTC_C".to_string(),
            threshold: 0.0,
            agent_ids: vec!["robot".to_string(), "p1".to_string()],
            steps: 2,
            pairs: vec![PairInteraction {
                ego: "robot".to_string(),
                other: "p1".to_string(),
                states: vec!["--+-".to_string(), "-0+-".to_string()],
                alpha: vec![0.0, 0.125, 0.25],
            }],
        },
        warnings: vec![Warning {
            code: warning_codes::UNKNOWN_AGENT.to_string(),
            agent: Some("p9".to_string()),
            message: "ids names `p9`, which is not in the snapshot".to_string(),
        }],
        timings: Timings {
            queue_us: 12,
            inference_us: 0,
            total_us: 80,
            batch_size: 1,
        },
    }
}

/// One frame of a stream: the robot and a pedestrian, with forecast options.
pub fn observation() -> Observation {
    Observation {
        version: PROTOCOL_VERSION,
        seq: 42,
        stamp: 16.8,
        frame_id: "map".to_string(),
        agents: vec![
            ObservedAgent {
                id: "robot".to_string(),
                kind: AgentKind::Robot,
                x: 0.5,
                y: -1.25,
            },
            ObservedAgent {
                id: "p1".to_string(),
                kind: AgentKind::Pedestrian,
                x: 3.0,
                y: 2.0,
            },
        ],
        static_objects: vec![StaticObject {
            id: "door".to_string(),
            x: 5.0,
            y: 0.0,
        }],
        model: Some("zara1".to_string()),
        options: PredictOptions {
            samples: Some(5),
            seed: Some(7),
            ..PredictOptions::default()
        },
    }
}
