//! Every message survives encode → decode unchanged in every codec it supports.

#![allow(clippy::unwrap_used)] // tests may unwrap

mod common;

use neurosym_proto::*;

fn roundtrip<T: Message + PartialEq + std::fmt::Debug>(codec: Codec, value: &T) {
    let bytes = codec.encode(value).unwrap();
    let back: T = codec.decode(&bytes, &DecodeLimits::default()).unwrap();
    assert_eq!(&back, value, "{} through {codec}", T::NAME);
}

fn both<T: Message + PartialEq + std::fmt::Debug>(value: &T) {
    roundtrip(Codec::Json, value);
    roundtrip(Codec::Bincode, value);
}

#[test]
fn snapshot_roundtrips_in_both_codecs() {
    both(&common::snapshot());
}

#[test]
fn snapshot_variants_roundtrip_in_both_codecs() {
    let mut snap = common::snapshot();
    snap.options = PredictOptions::default();
    both(&snap);
    snap.options.horizon = Some(Horizon::Steps(12));
    both(&snap);
    snap.static_objects.clear();
    snap.agents.clear();
    both(&snap);
    both(&Snapshot::new("", 0.0, "", vec![]));
}

#[test]
fn forecast_roundtrips_in_both_codecs() {
    let mut forecast = common::forecast();
    both(&forecast);
    forecast.interactions = None;
    forecast.warnings.clear();
    forecast.agents[0].samples.clear();
    both(&forecast);
}

#[test]
fn qtc_labels_and_observations_roundtrip_in_both_codecs() {
    let mut labels = common::qtc_labels();
    both(&labels);
    labels.warnings.clear();
    labels.interactions.pairs.clear();
    both(&labels);
    let mut frame = common::observation();
    both(&frame);
    frame.model = None;
    frame.static_objects.clear();
    frame.agents.clear();
    both(&frame);
}

#[test]
fn error_reply_roundtrips_in_both_codecs_for_every_code() {
    for code in ErrorCode::ALL {
        let mut reply = common::error_reply();
        reply.code = code;
        both(&reply);
    }
}

#[test]
fn control_messages_roundtrip_in_json() {
    roundtrip(Codec::Json, &common::model_list());
    roundtrip(Codec::Json, &common::health());
    roundtrip(Codec::Json, &common::stats());
    for status in [
        HealthStatus::Ok,
        HealthStatus::Degraded,
        HealthStatus::Draining,
    ] {
        let mut health = common::health();
        health.status = status;
        roundtrip(Codec::Json, &health);
    }
}

#[test]
fn control_messages_refuse_bincode_decoding() {
    let limits = DecodeLimits::default();
    // An empty model list would even decode, but the rule is per message type, not per value.
    let empty = ModelList::new(vec![], vec![]);
    let bytes = Codec::Bincode.encode(&empty).unwrap();
    let err = Codec::Bincode
        .decode::<ModelList>(&bytes, &limits)
        .unwrap_err();
    assert!(
        matches!(
            err,
            DecodeError::JsonOnly {
                message: "model_list"
            }
        ),
        "{err}"
    );
    assert_eq!(err.code(), ErrorCode::BadRequest);
    let err = Codec::Bincode.decode::<Health>(&[1], &limits).unwrap_err();
    assert!(matches!(err, DecodeError::JsonOnly { .. }), "{err}");
    let err = Codec::Bincode.decode::<Stats>(&[1], &limits).unwrap_err();
    assert!(err.to_string().contains("application/json"), "{err}");
}

#[test]
fn bincode_is_compact() {
    // bincode is smaller (floats are 8 raw bytes) and, above all, cheaper to parse.
    let forecast = common::forecast();
    let json = Codec::Json.encode(&forecast).unwrap();
    let bin = Codec::Bincode.encode(&forecast).unwrap();
    assert!(
        bin.len() < json.len(),
        "bincode {} vs json {}",
        bin.len(),
        json.len()
    );
    // The version is the first byte of every bincode message.
    assert_eq!(bin[0], 1);
}

#[test]
fn bincode_carries_non_finite_numbers_unchanged() {
    // The proto layer does not check meaning: NaN reaches the server, which rejects it.
    let mut snap = common::snapshot();
    snap.agents[0].history[0].x = f64::NAN;
    snap.stamp = f64::INFINITY;
    let bytes = Codec::Bincode.encode(&snap).unwrap();
    let back: Snapshot = Codec::Bincode
        .decode(&bytes, &DecodeLimits::default())
        .unwrap();
    assert!(back.agents[0].history[0].x.is_nan());
    assert_eq!(back.stamp, f64::INFINITY);
}
