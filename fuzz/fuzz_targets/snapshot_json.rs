//! Any bytes through the server's JSON snapshot decode: it must return (a value or a typed
//! error) without panicking, and what decodes must survive a re-encode unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neurosym_proto::{Codec, DecodeLimits, Snapshot};

fuzz_target!(|data: &[u8]| {
    let limits = DecodeLimits::default();
    if let Ok(snapshot) = Codec::Json.decode::<Snapshot>(data, &limits) {
        // JSON writes non-finite floats as null, which does not decode back: compare the
        // re-encoded bytes of a second round instead of the values.
        let once = Codec::Json
            .encode(&snapshot)
            .expect("a decoded snapshot encodes");
        if let Ok(again) = Codec::Json.decode::<Snapshot>(&once, &limits) {
            let twice = Codec::Json
                .encode(&again)
                .expect("a decoded snapshot encodes");
            assert_eq!(once, twice, "JSON re-encode is not stable");
        }
    }
});
