//! Bad payloads give the right typed error, quickly and without panicking.

#![allow(clippy::unwrap_used)] // tests may unwrap

mod common;

use std::time::{Duration, Instant};

use neurosym_proto::*;

fn limits() -> DecodeLimits {
    DecodeLimits::default()
}

fn json_err(text: &str) -> DecodeError {
    Codec::Json
        .decode::<Snapshot>(text.as_bytes(), &limits())
        .unwrap_err()
}

fn bincode_err(bytes: &[u8]) -> DecodeError {
    Codec::Bincode
        .decode::<Snapshot>(bytes, &limits())
        .unwrap_err()
}

/// bincode varint of a u64 that needs the 8-byte form: marker 253, then little endian.
fn varint_u64(n: u64) -> Vec<u8> {
    let mut out = vec![253];
    out.extend_from_slice(&n.to_le_bytes());
    out
}

#[test]
fn malformed_json_names_line_and_column() {
    let err = json_err("{\"request_id\": \"r1\",\n \"stamp\": 12.0,,}");
    assert!(matches!(err, DecodeError::Json(_)), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("line 2 column"), "{text}");
    assert_eq!(err.code(), ErrorCode::BadRequest);
    for bad in [
        "",
        "   ",
        "{",
        "nul",
        "{\"request_id\": \"r1\"} trailing",
        "\u{feff}{}",
    ] {
        assert!(matches!(json_err(bad), DecodeError::Json(_)), "{bad:?}");
    }
}

#[test]
fn wrong_types_and_missing_fields_name_the_field() {
    let text =
        json_err(r#"{"request_id": 5, "stamp": 1.0, "frame_id": "map", "agents": []}"#).to_string();
    assert!(
        text.contains("invalid type: integer `5`, expected a string"),
        "{text}"
    );
    let text = json_err(r#"{"request_id": "r", "frame_id": "map", "agents": []}"#).to_string();
    assert!(text.contains("missing field `stamp`"), "{text}");
    let text = json_err(
        r#"{"request_id": "r", "stamp": 1.0, "frame_id": "map",
            "agents": [{"id": "a", "history": [{"t": 0, "x": "1", "y": 2}]}]}"#,
    )
    .to_string();
    assert!(text.contains("expected f64"), "{text}");
    let text = json_err(
        r#"{"request_id": "r", "stamp": 1.0, "frame_id": "map", "agents": [],
            "options": {"horizon": {"minutes": 2}}}"#,
    )
    .to_string();
    assert!(text.contains("unknown variant `minutes`"), "{text}");
    let text = json_err(
        r#"{"request_id": "r", "stamp": 1.0, "frame_id": "map", "agents": [],
            "options": {"samples": -1}}"#,
    )
    .to_string();
    assert!(text.contains("expected u32"), "{text}");
}

#[test]
fn json_cannot_carry_non_finite_numbers() {
    for bad in ["NaN", "Infinity", "1e999"] {
        let text =
            format!(r#"{{"request_id": "r", "stamp": {bad}, "frame_id": "map", "agents": []}}"#);
        assert!(matches!(json_err(&text), DecodeError::Json(_)), "{bad}");
    }
    // Encoding a NaN writes null, which then fails to decode: never a silent NaN.
    let mut snap = common::snapshot();
    snap.stamp = f64::NAN;
    let bytes = Codec::Json.encode(&snap).unwrap();
    let err = Codec::Json
        .decode::<Snapshot>(&bytes, &limits())
        .unwrap_err();
    assert!(matches!(err, DecodeError::Json(_)), "{err:?}");
}

#[test]
fn oversized_payloads_are_refused_before_decoding() {
    let small = DecodeLimits::new(64);
    let payload = vec![b' '; 65];
    for codec in [Codec::Json, Codec::Bincode] {
        let err = codec.decode::<Snapshot>(&payload, &small).unwrap_err();
        assert!(
            matches!(
                err,
                DecodeError::TooLarge {
                    size: 65,
                    limit: 64
                }
            ),
            "{err:?}"
        );
        assert_eq!(err.code(), ErrorCode::PayloadTooLarge);
        assert_eq!(
            err.to_string(),
            "payload is 65 bytes, over the limit of 64 bytes"
        );
        let err = codec
            .decode_unversioned::<Snapshot>(&payload, &small)
            .unwrap_err();
        assert!(matches!(err, DecodeError::TooLarge { .. }));
    }
    // Exactly at the limit is allowed through to the decoder.
    let ok = Codec::Bincode
        .encode(&Snapshot::new("", 0.0, "", vec![]))
        .unwrap();
    let exact = DecodeLimits::new(ok.len());
    Codec::Bincode.decode::<Snapshot>(&ok, &exact).unwrap();
}

#[test]
fn deep_json_nesting_hits_the_recursion_limit() {
    let deep = "[".repeat(10_000);
    let start = Instant::now();
    assert!(matches!(json_err(&deep), DecodeError::Json(_)));
    // Inside a free-form field (the model manifest) the recursion limit is what stops it.
    let text = format!(
        r#"{{"models": [{{"name": "m", "version": "1", "architecture": "cv", "loaded_at": 0,
            "obs_len": 1, "pred_len": 1, "time_step": 0.4, "manifest": {deep}}}]}}"#
    );
    let err = Codec::Json
        .decode::<ModelList>(text.as_bytes(), &limits())
        .unwrap_err();
    assert!(
        err.to_string().contains("recursion limit exceeded"),
        "{err}"
    );
    // And in a field whose type expects no nesting.
    let text = format!(r#"{{"request_id": "r", "stamp": 1.0, "frame_id": {deep}}}"#);
    assert!(matches!(json_err(&text), DecodeError::Json(_)));
    assert!(start.elapsed() < Duration::from_secs(1));
}

#[test]
fn bincode_garbage_errors() {
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    for len in 0..512 {
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 24) as u8
            })
            .collect();
        // Garbage must never panic; it may at worst decode into some odd snapshot.
        let _ = Codec::Bincode.decode::<Snapshot>(&bytes, &limits());
        let _ = Codec::Bincode.decode::<Forecast>(&bytes, &limits());
        let _ = Codec::Bincode.decode::<ErrorReply>(&bytes, &limits());
    }
    let text = bincode_err(&[]).to_string();
    assert!(text.contains("ends early"), "{text}");
    // JSON sent with the bincode encoding: a clear bincode error, not a panic.
    let json = Codec::Json.encode(&common::snapshot()).unwrap();
    assert!(matches!(bincode_err(&json), DecodeError::Bincode(_)));
    // Bad enum variant index and bad UTF-8.
    let err = Codec::Bincode
        .decode::<ErrorReply>(&[1, 0, 42, 0], &limits())
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("integer `42`, expected variant index"),
        "{err}"
    );
    let err = Codec::Bincode
        .decode::<ErrorReply>(&[1, 2, 0xff, 0xfe, 0, 0], &limits())
        .unwrap_err();
    assert!(err.to_string().contains("UTF-8"), "{err}");
}

#[test]
fn truncated_bincode_errors_at_every_length() {
    let full = Codec::Bincode.encode(&common::snapshot()).unwrap();
    for cut in 0..full.len() {
        let err = bincode_err(&full[..cut]);
        assert!(
            matches!(err, DecodeError::Bincode(_)),
            "cut at {cut}: {err:?}"
        );
        assert_eq!(err.code(), ErrorCode::BadRequest);
    }
    let full = Codec::Bincode.encode(&common::forecast()).unwrap();
    for cut in (0..full.len()).step_by(7) {
        assert!(
            Codec::Bincode
                .decode::<Forecast>(&full[..cut], &limits())
                .is_err()
        );
    }
}

#[test]
fn bincode_trailing_bytes_are_refused() {
    let mut bytes = Codec::Bincode.encode(&common::error_reply()).unwrap();
    bytes.extend_from_slice(&[0, 0, 0]);
    let err = Codec::Bincode
        .decode::<ErrorReply>(&bytes, &limits())
        .unwrap_err();
    assert!(
        matches!(err, DecodeError::TrailingBytes { extra: 3 }),
        "{err:?}"
    );
}

#[test]
fn huge_length_prefixes_fail_fast() {
    let start = Instant::now();
    // 10 bytes: version 1, then a request_id string claiming 2^40 bytes.
    let mut bytes = vec![1];
    bytes.extend(varint_u64(1 << 40));
    assert_eq!(bytes.len(), 10);
    let err = bincode_err(&bytes);
    assert!(err.to_string().contains("decode cap"), "{err}");
    // 10 bytes: a Vec<StampedPoint> claiming 2^40 elements, then one byte.
    let mut bytes = varint_u64(1 << 40);
    bytes.push(0);
    assert_eq!(bytes.len(), 10);
    let err = Codec::Bincode
        .decode_unversioned::<Vec<StampedPoint>>(&bytes, &limits())
        .unwrap_err();
    assert!(matches!(err, DecodeError::Bincode(_)), "{err:?}");
    // A snapshot whose agent list claims 2^40 agents.
    let mut bytes = vec![1, 0];
    bytes.extend_from_slice(&0.0f64.to_le_bytes());
    bytes.push(0);
    bytes.extend(varint_u64(1 << 40));
    assert!(matches!(bincode_err(&bytes), DecodeError::Bincode(_)));
    assert!(start.elapsed() < Duration::from_secs(1));
}

#[test]
fn other_versions_are_unsupported() {
    let mut snap = common::snapshot();
    snap.version = 2;
    for codec in [Codec::Json, Codec::Bincode] {
        let bytes = codec.encode(&snap).unwrap();
        let err = codec.decode::<Snapshot>(&bytes, &limits()).unwrap_err();
        assert!(
            matches!(
                err,
                DecodeError::UnsupportedVersion {
                    got: 2,
                    supported: 1
                }
            ),
            "{codec}: {err:?}"
        );
        assert_eq!(err.code(), ErrorCode::UnsupportedVersion);
        assert!(err.to_string().contains("neurosym/v1/"), "{err}");
    }
    // A JSON v2 message whose body does not fit v1 still reads as a version problem.
    let err = json_err(r#"{"version": 2, "scene": {"agents": []}}"#);
    assert!(
        matches!(err, DecodeError::UnsupportedVersion { got: 2, .. }),
        "{err:?}"
    );
    // A v1 body that does not parse is a JSON error, not a version problem.
    let err = json_err(r#"{"version": 1, "scene": {}}"#);
    assert!(matches!(err, DecodeError::Json(_)), "{err:?}");
    let err = json_err(r#"{"version": "one"}"#);
    assert!(matches!(err, DecodeError::Json(_)), "{err:?}");
    let err = Codec::Json
        .decode::<Forecast>(br#"{"version": 0}"#, &limits())
        .unwrap_err();
    assert!(
        matches!(err, DecodeError::UnsupportedVersion { got: 0, .. }),
        "{err:?}"
    );
}
