//! Every JSON example in `proto/README.md` decodes as the message its fence names
//! (```` ```json snapshot ````), so the README cannot drift from the types.

#![allow(clippy::unwrap_used)] // tests may unwrap

use neurosym_proto::*;

fn check<T: Message + serde::Serialize>(text: &str) {
    let value: T = Codec::Json
        .decode(text.as_bytes(), &DecodeLimits::default())
        .unwrap_or_else(|err| panic!("README {} example: {err}\n{text}", T::NAME));
    // Every field the example shows is a real field: nothing is silently ignored.
    let example: serde_json::Value = serde_json::from_str(text).unwrap();
    let back = serde_json::to_value(&value).unwrap();
    assert_fields_exist(&example, &back, T::NAME);
}

fn assert_fields_exist(example: &serde_json::Value, back: &serde_json::Value, at: &str) {
    match (example, back) {
        (serde_json::Value::Object(ex), serde_json::Value::Object(bk)) => {
            for (key, value) in ex {
                let path = format!("{at}.{key}");
                let other = bk
                    .get(key)
                    .unwrap_or_else(|| panic!("README shows unknown field {path}"));
                // A model manifest is free-form: it is echoed, not checked.
                if key != "manifest" {
                    assert_fields_exist(value, other, &path);
                }
            }
        }
        (serde_json::Value::Array(ex), serde_json::Value::Array(bk)) => {
            for (i, (e, b)) in ex.iter().zip(bk).enumerate() {
                assert_fields_exist(e, b, &format!("{at}[{i}]"));
            }
        }
        _ => {}
    }
}

#[test]
fn readme_json_examples_decode() {
    let readme = include_str!("../README.md");
    let mut seen = Vec::new();
    let mut lines = readme.lines();
    while let Some(line) = lines.next() {
        let Some(name) = line.strip_prefix("```json ") else {
            continue;
        };
        let body: Vec<&str> = lines.by_ref().take_while(|l| *l != "```").collect();
        let text = body.join("\n");
        match name.trim() {
            "snapshot" => check::<Snapshot>(&text),
            "forecast" => check::<Forecast>(&text),
            "error_reply" => check::<ErrorReply>(&text),
            "model_list" => check::<ModelList>(&text),
            "health" => check::<Health>(&text),
            "stats" => check::<Stats>(&text),
            other => panic!("README example of unknown message {other:?}"),
        }
        seen.push(name.trim().to_string());
    }
    for name in [
        "snapshot",
        "forecast",
        "error_reply",
        "model_list",
        "health",
        "stats",
    ] {
        assert!(
            seen.iter().any(|s| s == name),
            "README has no {name} example"
        );
    }
}
