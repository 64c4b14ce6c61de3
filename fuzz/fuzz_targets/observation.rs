//! Any bytes through the streaming mode's Observation decode, in both codecs: it must return a
//! value or a typed error without panicking, and what decodes must re-encode stably.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neurosym_proto::{Codec, DecodeLimits, Observation};

fn round_trip(codec: Codec, data: &[u8], limits: &DecodeLimits) {
    if let Ok(observation) = codec.decode::<Observation>(data, limits) {
        // JSON writes non-finite floats as null, which does not decode back: compare the
        // re-encoded bytes of a second round instead of the values.
        let once = codec
            .encode(&observation)
            .expect("a decoded observation encodes");
        if let Ok(again) = codec.decode::<Observation>(&once, limits) {
            let twice = codec.encode(&again).expect("a decoded observation encodes");
            assert_eq!(once, twice, "{codec:?} re-encode is not stable");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let limits = DecodeLimits::default();
    round_trip(Codec::Json, data, &limits);
    round_trip(Codec::Bincode, data, &limits);
});
