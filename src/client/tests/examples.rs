//! Every example scene in `examples/` is a valid `Snapshot` with the shape its name promises,
//! and the Python example pins the eclipse-zenoh release matching the zenoh crate.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use neurosym_proto::{Codec, DecodeLimits, Snapshot};

fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn scene(name: &str) -> anyhow::Result<Snapshot> {
    let bytes = std::fs::read(examples().join(name))?;
    Ok(Codec::Json.decode(&bytes, &DecodeLimits::default())?)
}

#[test]
fn every_example_file_decodes_as_a_snapshot() -> anyhow::Result<()> {
    let mut count = 0;
    for entry in std::fs::read_dir(examples())? {
        let path = entry?.path();
        if path.extension().is_some_and(|e| e == "json") {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let s = scene(&name).map_err(|e| anyhow::anyhow!("{name}: {e:#}"))?;
            for agent in &s.agents {
                let last = agent.history.last().map(|p| p.t);
                assert_eq!(
                    last,
                    Some(s.stamp),
                    "{name}: {} ends at the stamp",
                    agent.id
                );
                assert!(
                    agent.history.windows(2).all(|w| w[0].t < w[1].t),
                    "{name}: {} is oldest first",
                    agent.id
                );
            }
            count += 1;
        }
    }
    assert!(count >= 3, "found {count} example scenes");
    Ok(())
}

#[test]
fn example_scenes_have_their_promised_shape() -> anyhow::Result<()> {
    let crossing = scene("scene-crossing.json")?;
    assert_eq!(crossing.agents.len(), 4);
    assert!(crossing.agents.iter().all(|a| a.history.len() == 8));
    let cafe = scene("scene-cafe.json")?;
    assert!(cafe.static_objects.iter().any(|o| o.id.contains("door")));
    assert!(cafe.static_objects.iter().any(|o| o.id.contains("bar")));
    let short = scene("scene-short-history.json")?;
    assert_eq!(short.agents.len(), 1);
    assert_eq!(short.agents[0].history.len(), 2);
    Ok(())
}

#[test]
fn python_package_pins_the_zenoh_release() -> anyhow::Result<()> {
    let root = examples().join("..");
    let pyproject = std::fs::read_to_string(root.join("clients/python/pyproject.toml"))?;
    // The Rust side builds zenoh =1.10.2 (workspace Cargo.toml); the wire protocol of the
    // Python binding must match it.
    assert!(
        pyproject.contains("\"eclipse-zenoh==1.10.2\""),
        "{pyproject}"
    );
    let cargo = std::fs::read_to_string(root.join("Cargo.toml"))?;
    assert!(cargo.contains("zenoh = { version = \"=1.10.2\""), "{cargo}");
    Ok(())
}
