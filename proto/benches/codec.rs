//! Codec costs of the predict round trip: encode and decode of a 20-agent snapshot (8 observed
//! points each) and of its forecast (20 agents × K = 20 samples × 12 points), in bincode and JSON,
//! through `Codec::encode` / `Codec::decode` (the calls the server and the clients make).
//!
//! `cargo bench -p neurosym-proto --bench codec`

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neurosym_proto::{
    AgentForecast, AgentKind, AgentTrack, Codec, DecodeLimits, Forecast, ModelRef,
    PROTOCOL_VERSION, Snapshot, StampedPoint, Timings,
};

const AGENTS: usize = 20;
const OBS: usize = 8;
const SAMPLES: usize = 20;
const HORIZON: usize = 12;

fn snapshot() -> Snapshot {
    let agents = (0..AGENTS)
        .map(|a| AgentTrack {
            id: format!("ped-{a}"),
            kind: AgentKind::default(),
            history: (0..OBS)
                .map(|t| StampedPoint {
                    t: 100.0 + 0.4 * t as f64,
                    x: 1.37 * a as f64 + 0.41 * t as f64,
                    y: -2.9 + 0.173 * (a * t) as f64,
                })
                .collect(),
        })
        .collect();
    Snapshot::new("bench-0001", 102.8, "map", agents)
}

fn forecast() -> Forecast {
    Forecast {
        version: PROTOCOL_VERSION,
        request_id: "bench-0001".into(),
        stamp: 102.8,
        frame_id: "map".into(),
        model: ModelRef {
            name: "default".into(),
            version: "1765600000-s0".into(),
        },
        time_step: 0.4,
        horizon: HORIZON as u32,
        agents: (0..AGENTS)
            .map(|a| AgentForecast {
                id: format!("ped-{a}"),
                samples: (0..SAMPLES)
                    .map(|k| {
                        (0..HORIZON)
                            .map(|t| {
                                [
                                    1.37 * a as f64 + 0.4123 * t as f64 + 0.01 * k as f64,
                                    -2.9 + 0.1731 * t as f64 - 0.003 * k as f64,
                                ]
                            })
                            .collect()
                    })
                    .collect(),
                modes: Vec::new(),
            })
            .collect(),
        interactions: None,
        warnings: Vec::new(),
        timings: Timings::default(),
    }
}

fn bench_codecs(c: &mut Criterion) {
    let limits = DecodeLimits::default();
    let snap = snapshot();
    let fc = forecast();
    let mut g = c.benchmark_group("codec");
    for codec in [Codec::Bincode, Codec::Json] {
        let name = match codec {
            Codec::Bincode => "bincode",
            Codec::Json => "json",
        };
        let snap_bytes = codec.encode(&snap).expect("encode snapshot");
        let fc_bytes = codec.encode(&fc).expect("encode forecast");
        eprintln!(
            "{name}: snapshot {} bytes, forecast {} bytes",
            snap_bytes.len(),
            fc_bytes.len()
        );
        g.throughput(Throughput::Bytes(snap_bytes.len() as u64));
        g.bench_function(format!("snapshot20/encode/{name}"), |b| {
            b.iter(|| codec.encode(black_box(&snap)))
        });
        g.bench_function(format!("snapshot20/decode/{name}"), |b| {
            b.iter(|| codec.decode::<Snapshot>(black_box(&snap_bytes), &limits))
        });
        g.throughput(Throughput::Bytes(fc_bytes.len() as u64));
        g.bench_function(format!("forecast20x20x12/encode/{name}"), |b| {
            b.iter(|| codec.encode(black_box(&fc)))
        });
        g.bench_function(format!("forecast20x20x12/decode/{name}"), |b| {
            b.iter(|| codec.decode::<Forecast>(black_box(&fc_bytes), &limits))
        });
    }
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(30)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_secs(2))
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench_codecs
}
criterion_main!(benches);
