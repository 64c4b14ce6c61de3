//! neurosym-nets: the neural trajectory predictors of NeuroSyM, in candle.
//!
//! # Layout
//! - [`error`]: the crate's error type ([`Error`], [`Result`]).
//! - [`sgan`]: Social GAN (SGAN-20V-20, SGAN-20VP-20) and NeuroSyM-SGAN: generator, discriminator,
//!   pooling layers, scene index and losses. Tensor names follow the PyTorch originals, so the released
//!   SGAN checkpoints (converted to safetensors) load directly.
//! - [`darnn`]: DA-RNN and NeuroSyM DA-RNN (dual-stage attention RNN over a cluster's series) and its
//!   predictor.
//! - [`predictor`]: the [`predictor::Predictor`] trait (what the evaluator and the server call), the `cv` predictor.
//! - [`sgan_predictor`]: the SGAN family as a predictor (batched, seeded), and the NeuroSyM pair weights.
//! - [`fast`]: the dedicated CPU inference path of the SGAN family (plain f32 kernels, the default
//!   for serving).
//! - [`model_file`]: model files (`.safetensors` + JSON manifest), atomic writes, typed load errors.
//! - [`loader`]: any model file → a predictor, with the warm-up check.
//! - [`optim`]: Adam with a checkpointable state and global-norm clipping.
//! - [`init`]: seeded re-initialisation of a model's variables in name order (the shared part of the
//!   SGAN and DA-RNN init schemes).
//!
//! Models take tensors in and give tensors out (f32, time-major `(T, agents, 2)`); data windows and random
//! numbers live in `neurosym-core`.

mod activation;
pub mod darnn;
pub mod error;
pub mod fast;
pub mod init;
pub mod loader;
pub mod model_file;
pub mod optim;
pub mod predictor;
pub mod sgan;
pub mod sgan_predictor;

pub use error::{Error, Result};

/// Makes candle's CPU math single-threaded unless the user chose otherwise: sets
/// `RAYON_NUM_THREADS=1` when it is unset. The binaries call it first thing in `main`: the models
/// are small and overhead-bound (parallelism comes from batching and from one worker or job per
/// core), and single-threaded arithmetic is deterministic, so training runs resume bit-exactly.
///
/// Call it before any other thread exists: changing the environment while another thread may
/// read it is unsound, which is the only reason this function needs `unsafe`.
#[allow(unsafe_code)]
pub fn default_single_threaded_math() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        // SAFETY: documented precondition: called at the start of `main`, before any thread starts.
        unsafe { std::env::set_var("RAYON_NUM_THREADS", "1") };
    }
    keep_freed_memory();
}

/// Tells glibc's allocator to keep freed memory in the process for reuse: no `mmap` per large
/// block and no trimming of the heap. Candle allocates a fresh buffer for every tensor; a training
/// iteration creates and frees tensors of tens to hundreds of MB (the pair tensors of pooling), and
/// with glibc's defaults each one is a new `mmap` whose pages the kernel faults in and zeroes: that
/// was a third of a training iteration (docs/training.md, "Memory allocator"). The price is that
/// the process's resident size stays at its peak. A no-op on other C libraries.
#[allow(unsafe_code)]
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator parameters; it is thread-safe in glibc.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}
