//! Golden-vector tests: the released SGAN generators, run by this crate, against the tensors captured from
//! the original PyTorch code (`data/sgan-released/golden/`).
//!
//! Run with `--nocapture` to see the measured max abs diff of every tensor.

use std::collections::HashMap;
use std::error::Error;
use std::path::PathBuf;

use candle_core::{DType, Device, Tensor};
use candle_nn::VarBuilder;
use neurosym_nets::sgan::{Generator, SceneIndex, SganConfig, relative_to_abs};

type TestResult<T = ()> = std::result::Result<T, Box<dyn Error>>;

const TOL: f32 = 1e-5;
const GOLDEN_FILES: [&str; 3] = [
    "sgan-20vp-20_zara1_12.safetensors",
    "sgan-20v-20_zara1_12.safetensors",
    "sgan-20vp-20_eth_8.safetensors",
];

fn reference_dir() -> PathBuf {
    neurosym_core::dataset::data_root(None).join(neurosym_core::dataset::SGAN_RELEASED_DIR)
}

/// One golden file: its tensors, the generator built from the weights it names, and its config.
struct Golden {
    name: String,
    tensors: HashMap<String, Tensor>,
    generator: Generator,
}

impl Golden {
    fn load(file: &str) -> TestResult<Self> {
        let dev = Device::Cpu;
        let golden_dir = reference_dir().join("golden");
        let bytes = std::fs::read(golden_dir.join(file))?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)?;
        let meta = header
            .metadata()
            .clone()
            .ok_or("golden file has no metadata")?;
        let weights = meta.get("weights").ok_or("no `weights` metadata")?;
        let args: serde_json::Value =
            serde_json::from_str(meta.get("args").ok_or("no `args` metadata")?)?;
        let cfg = SganConfig::from_sgan_args(&args)?;
        let weight_bytes = std::fs::read(reference_dir().join(weights))?;
        let vb = VarBuilder::from_buffered_safetensors(weight_bytes, DType::F32, &dev)?;
        let generator = Generator::new(&cfg, vb)?;
        let tensors = candle_core::safetensors::load_buffer(&bytes, &dev)?;
        Ok(Self {
            name: file.trim_end_matches(".safetensors").to_string(),
            tensors,
            generator,
        })
    }

    fn get(&self, key: &str) -> TestResult<&Tensor> {
        Ok(self
            .tensors
            .get(key)
            .ok_or_else(|| format!("{}: missing {key}", self.name))?)
    }

    /// The prefixes of the cases in the file: `scene0.`, `scene1.`, … and `batch.`.
    fn cases(&self) -> Vec<String> {
        let mut cases: Vec<String> = self
            .tensors
            .keys()
            .filter_map(|k| k.split_once('.').map(|(p, _)| p.to_string()))
            .collect();
        cases.sort();
        cases.dedup();
        cases
    }
}

fn max_abs_diff(a: &Tensor, b: &Tensor) -> TestResult<f32> {
    if a.dims() != b.dims() {
        return Err(format!("shape {:?} vs {:?}", a.dims(), b.dims()).into());
    }
    Ok((a - b)?.abs()?.flatten_all()?.max(0)?.to_scalar::<f32>()?)
}

/// Runs every case of every golden file; returns the worst diff per tensor name.
fn run_all() -> TestResult<Vec<(String, f32)>> {
    let mut worst: Vec<(String, f32)> = Vec::new();
    let mut record = |name: &str, d: f32| match worst.iter_mut().find(|(n, _)| n == name) {
        Some((_, w)) => *w = w.max(d),
        None => worst.push((name.to_string(), d)),
    };
    for file in GOLDEN_FILES {
        let g = Golden::load(file)?;
        let obs_len = g.generator.config().obs_len;
        for case in g.cases() {
            let t = |k: &str| g.get(&format!("{case}.{k}"));
            let obs_traj = t("obs_traj")?;
            let obs_rel = t("obs_traj_rel")?;
            let scenes = SceneIndex::from_seq_start_end(t("seq_start_end")?)?;
            // (S, 8) -> (k = 1, S, 8)
            let noise = t("noise")?.unsqueeze(0)?;

            let final_h = g.generator.encode(obs_rel)?;
            let pool_h = g.generator.pool(&final_h, obs_traj, &scenes, None)?;
            let ctx = g.generator.context(&final_h, obs_traj, &scenes, None)?;
            let last_rel = obs_rel.get(obs_len - 1)?;
            let h0 = g.generator.decoder_h0(&ctx, &noise, &scenes, &last_rel)?;
            let rel = g.generator.decode(&ctx, &noise, &scenes, &last_rel)?;
            let abs = relative_to_abs(&rel, &obs_traj.get(obs_len - 1)?)?;
            let fwd = g
                .generator
                .forward(obs_traj, obs_rel, &scenes, None, &noise)?;

            let mut ours: Vec<(&str, Tensor)> = vec![
                ("encoder_final_h", final_h),
                ("decoder_h0", h0),
                ("pred_traj_fake_rel", rel.clone()),
                ("pred_traj_fake", abs),
            ];
            if g.tensors.contains_key(&format!("{case}.decoder_context")) {
                ours.push(("decoder_context", ctx));
            }
            match pool_h {
                Some(p) => ours.push(("pool_h", p)),
                None if g.tensors.contains_key(&format!("{case}.pool_h")) => {
                    return Err(
                        format!("{}: golden has pool_h, model has no pooling", g.name).into(),
                    );
                }
                None => {}
            }
            for (name, ours) in &ours {
                let d = max_abs_diff(ours, t(name)?)?;
                println!(
                    "{:<28} {:<7} {:<20} max |diff| = {d:.3e}",
                    g.name, case, name
                );
                assert!(
                    d <= TOL,
                    "{} {case} {name}: max abs diff {d} > {TOL}",
                    g.name
                );
                record(name, d);
            }
            let d = max_abs_diff(&fwd, &rel)?;
            assert!(
                d == 0.0,
                "forward differs from encode/context/decode by {d}"
            );
        }
    }
    Ok(worst)
}

#[test]
fn released_generators_match_golden_vectors() -> TestResult {
    let worst = run_all()?;
    for name in [
        "encoder_final_h",
        "pool_h",
        "decoder_h0",
        "pred_traj_fake_rel",
        "pred_traj_fake",
    ] {
        assert!(
            worst.iter().any(|(n, _)| n == name),
            "{name} was never compared"
        );
    }
    println!("worst over all files and cases:");
    for (name, d) in worst {
        println!("  {name:<20} {d:.3e}");
    }
    Ok(())
}

/// K samples in the batch dimension (one decoder run with batch k·n) equal K separate k = 1 decodes.
#[test]
fn k_samples_in_batch_equal_separate_calls() -> TestResult {
    let g = Golden::load(GOLDEN_FILES[0])?;
    let obs_len = g.generator.config().obs_len;
    let obs_traj = g.get("batch.obs_traj")?;
    let obs_rel = g.get("batch.obs_traj_rel")?;
    let scenes = SceneIndex::from_seq_start_end(g.get("batch.seq_start_end")?)?;
    let n = scenes.num_agents();
    let base = g.get("batch.noise")?; // (3, 8)
    // three different noise draws per scene: (k = 3, S = 3, 8)
    let noise = Tensor::stack(&[base.clone(), base.flip(&[0])?, (base * -0.5)?], 0)?;

    let final_h = g.generator.encode(obs_rel)?;
    let ctx = g.generator.context(&final_h, obs_traj, &scenes, None)?;
    let last_rel = obs_rel.get(obs_len - 1)?;
    let batched = g.generator.decode(&ctx, &noise, &scenes, &last_rel)?;
    let batched_abs = relative_to_abs(&batched, &obs_traj.get(obs_len - 1)?)?;
    assert_eq!(batched.dims(), &[12, 3 * n, 2]);
    let mut worst = 0f32;
    for s in 0..3 {
        let single_noise = noise.narrow(0, s, 1)?;
        let single = g
            .generator
            .decode(&ctx, &single_noise, &scenes, &last_rel)?;
        let single_abs = relative_to_abs(&single, &obs_traj.get(obs_len - 1)?)?;
        worst = worst.max(max_abs_diff(&batched.narrow(1, s * n, n)?, &single)?);
        worst = worst.max(max_abs_diff(
            &batched_abs.narrow(1, s * n, n)?,
            &single_abs,
        )?);
    }
    // the first sample used the golden noise: it must also match the golden output
    let golden = max_abs_diff(
        &batched.narrow(1, 0, n)?,
        g.get("batch.pred_traj_fake_rel")?,
    )?;
    println!("k = 3 batched vs separate: {worst:.3e}; sample 0 vs golden: {golden:.3e}");
    assert!(worst <= 1e-6, "batched vs separate differ by {worst}");
    assert!(golden <= TOL);
    // the samples really differ (noise reaches the output)
    let spread = max_abs_diff(&batched.narrow(1, 0, n)?, &batched.narrow(1, n, n)?)?;
    assert!(spread > 1e-3);
    Ok(())
}
