//! Any string as the QTC labeller's selector parameters: `QtcParams::parse` must return the
//! parameters or a typed error without panicking, and parameters that parse must print to a
//! parameter string that parses to the same parameters.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neurosym_proto::QtcParams;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(params) = QtcParams::parse(text) {
        let printed = params.to_parameters();
        let again = QtcParams::parse(&printed).expect("printed parameters parse");
        assert_eq!(again, params, "parameters do not survive print and parse: {printed:?}");
    }
});
