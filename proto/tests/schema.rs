//! The checked-in JSON Schemas match the types, and the bincode types stay bincode-safe.

#![allow(clippy::unwrap_used)] // tests may unwrap

use std::path::Path;

use neurosym_proto::schema::{schema_file_text, schemas};

#[test]
fn schema_files_are_up_to_date() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("schema");
    let update = std::env::var_os("NEUROSYM_UPDATE_SCHEMA").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (name, schema) in schemas() {
        let path = dir.join(&name);
        let want = schema_file_text(&schema);
        if update {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &want).unwrap();
            continue;
        }
        match std::fs::read_to_string(&path) {
            Ok(have) if have == want => {}
            _ => stale.push(name),
        }
    }
    assert!(
        stale.is_empty(),
        "proto/schema/{{{}}} differ from the Rust types; to update them run \
         `NEUROSYM_UPDATE_SCHEMA=1 cargo test -p neurosym-proto` and commit the result",
        stale.join(",")
    );
}

#[test]
fn schemas_describe_every_message() {
    let names: Vec<_> = schemas().into_iter().map(|(name, _)| name).collect();
    assert_eq!(
        names,
        [
            "snapshot.json",
            "forecast.json",
            "error_reply.json",
            "model_list.json",
            "health.json",
            "stats.json",
            "qtc_labels.json",
            "observation.json"
        ]
    );
    for (name, schema) in schemas() {
        let value = schema.as_value();
        assert!(value["properties"]["version"].is_object(), "{name}");
        assert!(value["description"].is_string(), "{name} has a doc comment");
    }
}

#[test]
fn bincode_types_avoid_attributes_bincode_cannot_decode() {
    // bincode's serde mode has no deserialize_any: these would break Snapshot, Forecast or
    // ErrorReply in bincode (the round-trip tests would catch it too, for the values tried).
    let sources = [
        ("snapshot.rs", include_str!("../src/snapshot.rs")),
        ("forecast.rs", include_str!("../src/forecast.rs")),
        ("error_reply.rs", include_str!("../src/error_reply.rs")),
        ("qtc_labels.rs", include_str!("../src/qtc_labels.rs")),
        ("observation.rs", include_str!("../src/observation.rs")),
    ];
    for (file, source) in sources {
        for banned in [
            "untagged",
            "flatten",
            "skip_serializing",
            "serde_json::Value",
            "tag =",
        ] {
            assert!(!source.contains(banned), "{file} uses `{banned}`");
        }
    }
}
