//! Any bytes as a model file, through the loader the server's hot reload uses (header,
//! manifest, tensors, shapes, then the warm-up forward): a typed error or a working predictor,
//! never a panic or an unbounded allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = neurosym_nets::loader::predictor_from_bytes("fuzz", data);
});
