//! Any bytes through the server's bincode snapshot decode: it must return (a value or a typed
//! error) without panicking or allocating past the claim cap, and what decodes must re-encode to
//! bytes that decode to the same value.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neurosym_proto::{Codec, DecodeLimits, Snapshot};

fuzz_target!(|data: &[u8]| {
    let limits = DecodeLimits::default();
    if let Ok(snapshot) = Codec::Bincode.decode::<Snapshot>(data, &limits) {
        let once = Codec::Bincode
            .encode(&snapshot)
            .expect("a decoded snapshot encodes");
        let again = Codec::Bincode
            .decode::<Snapshot>(&once, &limits)
            .expect("a re-encoded snapshot decodes");
        // Bytes, not values: NaN != NaN, and bincode carries NaN.
        let twice = Codec::Bincode
            .encode(&again)
            .expect("a decoded snapshot encodes");
        assert_eq!(once, twice, "bincode re-encode is not stable");
    }
});
