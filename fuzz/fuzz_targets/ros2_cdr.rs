//! Any bytes through the ROS 2 interface's CDR decoders (the two input types, and the two output
//! types a peer could echo back): each must return a message or a typed error without panicking,
//! and what decodes must re-encode to bytes that decode and re-encode the same.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neurosym_ros2::cdr;
use neurosym_ros2::msg::people::People;
use neurosym_ros2::msg::predicted::PredictedObjects;
use neurosym_ros2::msg::tracked::TrackedObjects;
use neurosym_ros2::msg::visualization::MarkerArray;
use serde::Serialize;
use serde::de::DeserializeOwned;

fn round_trip<T: Serialize + DeserializeOwned>(data: &[u8]) {
    if let Ok(message) = cdr::decode::<T>(data) {
        // NaN != NaN: compare the bytes of a second round, not the values.
        let once = cdr::encode(&message).expect("a decoded message encodes");
        let again: T = cdr::decode(&once).expect("an encoded message decodes");
        let twice = cdr::encode(&again).expect("a decoded message encodes");
        assert_eq!(once, twice, "CDR re-encode is not stable");
    }
}

fuzz_target!(|data: &[u8]| {
    round_trip::<TrackedObjects>(data);
    round_trip::<People>(data);
    round_trip::<PredictedObjects>(data);
    round_trip::<MarkerArray>(data);
});
