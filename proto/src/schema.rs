//! JSON Schemas of the top-level messages, as checked in under `proto/schema/`.
//!
//! The files are generated from the Rust types with schemars; the test
//! `schema_files_are_up_to_date` compares them, and `NEUROSYM_UPDATE_SCHEMA=1 cargo test -p
//! neurosym-proto` rewrites them.

use schemars::{JsonSchema, Schema, schema_for};

use crate::{
    ErrorReply, Forecast, Health, Message, ModelList, Observation, QtcLabels, Snapshot, Stats,
};

/// Every top-level message's schema, as `(file name, schema)`, for example
/// `("snapshot.json", ..)`.
pub fn schemas() -> Vec<(String, Schema)> {
    fn one<T: Message + JsonSchema>() -> (String, Schema) {
        (format!("{}.json", T::NAME), schema_for!(T))
    }
    vec![
        one::<Snapshot>(),
        one::<Forecast>(),
        one::<ErrorReply>(),
        one::<ModelList>(),
        one::<Health>(),
        one::<Stats>(),
        one::<QtcLabels>(),
        one::<Observation>(),
    ]
}

/// The checked-in text of a schema: keys sorted at every level (so that the text does not
/// depend on serde_json's `preserve_order` feature), pretty-printed, with a trailing newline.
pub fn schema_file_text(schema: &Schema) -> String {
    let sorted = sort_keys(schema.as_value().clone());
    let mut text = serde_json::to_string_pretty(&sorted)
        .expect("a serde_json::Value always serialises; this is a bug");
    text.push('\n');
    text
}

fn sort_keys(value: serde_json::Value) -> serde_json::Value {
    match value {
        serde_json::Value::Object(map) => {
            let mut entries: Vec<_> = map.into_iter().collect();
            entries.sort_by(|a, b| a.0.cmp(&b.0));
            serde_json::Value::Object(
                entries
                    .into_iter()
                    .map(|(k, v)| (k, sort_keys(v)))
                    .collect(),
            )
        }
        serde_json::Value::Array(items) => {
            serde_json::Value::Array(items.into_iter().map(sort_keys).collect())
        }
        other => other,
    }
}
