//! Loading any model file into a [`Predictor`], and the warm-up check every loaded model passes
//! before it serves (the trainer, the evaluator and the server share this path).

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use candle_core::Tensor;

use crate::darnn::DarnnPredictor;
use crate::fast::{FastSganPredictor, InferenceBackend};
use crate::model_file::{MANIFEST_KEY, ModelFileError, parse_model_file, read_metadata};
use crate::predictor::{Architecture, PredictOptions, Predictor, PreparedScene};
use crate::sgan_predictor::SganPredictor;

/// Builds a predictor from model-file bytes; `name` is what it will be served as.
///
/// Accepts NeuroSyM model files (manifest in the metadata) and SGAN's released checkpoints as
/// converted in `data/sgan-released` (metadata `args` and `variant`).
///
/// The SGAN family is served by [`FastSganPredictor`] (the default [`InferenceBackend`]);
/// [`predictor_from_bytes_with`] chooses.
pub fn predictor_from_bytes(
    name: &str,
    bytes: &[u8],
) -> Result<Arc<dyn Predictor>, ModelFileError> {
    predictor_from_bytes_with(name, bytes, InferenceBackend::default())
}

/// [`predictor_from_bytes`] with the SGAN family's backend chosen by the caller.
pub fn predictor_from_bytes_with(
    name: &str,
    bytes: &[u8],
    backend: InferenceBackend,
) -> Result<Arc<dyn Predictor>, ModelFileError> {
    let meta = read_metadata(bytes)?;
    let predictor: Arc<dyn Predictor> = if meta.contains_key(MANIFEST_KEY) {
        let file = parse_model_file(bytes)?;
        match file.manifest.architecture {
            Architecture::Sgan | Architecture::NeurosymSgan | Architecture::NeurosymSganConst => {
                let reference =
                    SganPredictor::from_manifest(name, &file.manifest, file.tensors.clone())?;
                sgan_family(backend, reference, &file.tensors)?
            }
            Architecture::Darnn | Architecture::NeurosymDarnn => Arc::new(
                DarnnPredictor::from_manifest(name, &file.manifest, file.tensors)?,
            ),
            other => {
                return Err(ModelFileError::Incompatible(format!(
                    "architecture {other} cannot be loaded by this build"
                )));
            }
        }
    } else if meta.contains_key("args") && meta.contains_key("variant") {
        let st = safetensors::SafeTensors::deserialize(bytes)
            .map_err(|e| ModelFileError::Corrupt(e.to_string()))?;
        let mut tensors = HashMap::new();
        for (tname, view) in st.tensors() {
            let t = candle_core::safetensors::Load::load(&view, &candle_core::Device::Cpu)
                .map_err(|e| ModelFileError::Corrupt(format!("tensor {tname}: {e}")))?;
            tensors.insert(tname, t);
        }
        let reference = SganPredictor::from_released(name, &meta, tensors.clone())?;
        sgan_family(backend, reference, &tensors)?
    } else {
        return Err(ModelFileError::MissingManifest);
    };
    warm_up(predictor.as_ref())?;
    Ok(predictor)
}

/// An SGAN-family model on `backend`: the candle predictor itself, or the fast predictor built from
/// it and the same tensors.
fn sgan_family(
    backend: InferenceBackend,
    reference: SganPredictor,
    tensors: &HashMap<String, Tensor>,
) -> Result<Arc<dyn Predictor>, ModelFileError> {
    Ok(match backend {
        InferenceBackend::Candle => Arc::new(reference),
        InferenceBackend::Fast => Arc::new(FastSganPredictor::from_candle(&reference, tensors)?),
    })
}

/// Reads a model file; the model is named after the file stem.
pub fn load_predictor(path: &Path) -> Result<Arc<dyn Predictor>, ModelFileError> {
    let bytes = std::fs::read(path).map_err(|reason| ModelFileError::Io {
        path: path.to_path_buf(),
        reason,
    })?;
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    predictor_from_bytes(name, &bytes)
}

/// Runs a synthetic 3-agent scene through the model and checks the output's shape and finiteness.
pub fn warm_up(predictor: &dyn Predictor) -> Result<(), ModelFileError> {
    let spec = predictor.spec();
    let p = 3;
    let mut positions = Vec::with_capacity(spec.obs_len * p);
    for t in 0..spec.obs_len {
        let t = t as f64;
        positions.extend([[0.5 * t, 0.0], [8.0 - 0.5 * t, 0.3], [2.0, 4.0 - 0.4 * t]]);
    }
    let scene = PreparedScene {
        obs_len: spec.obs_len,
        num_agents: p,
        positions,
        static_objects: Vec::new(),
    };
    let options = PredictOptions {
        samples: 2,
        horizon: spec.max_horizon,
        seed: 0,
    };
    let out = predictor
        .predict(&scene, options)
        .map_err(|e| ModelFileError::Incompatible(format!("warm-up forward failed: {e}")))?;
    let expected = options.samples * options.horizon * p;
    if out.positions.len() != expected {
        return Err(ModelFileError::Incompatible(format!(
            "warm-up forward returned {} points, expected {expected}",
            out.positions.len()
        )));
    }
    if out.positions.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ModelFileError::Incompatible(
            "warm-up forward produced non-finite positions".into(),
        ));
    }
    Ok(())
}
