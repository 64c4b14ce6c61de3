//! Choosing a codec from the zenoh encoding string and the payload.

use neurosym_proto::{Codec, ENCODING_BINCODE, ENCODING_JSON};

#[test]
fn encoding_strings_are_exact() {
    assert_eq!(ENCODING_JSON, "application/json");
    assert_eq!(ENCODING_BINCODE, "application/x-neurosym-bincode");
    assert_eq!(Codec::Json.encoding(), ENCODING_JSON);
    assert_eq!(Codec::Bincode.encoding(), ENCODING_BINCODE);
}

#[test]
fn from_encoding_matches_the_prefix() {
    for (encoding, codec) in [
        ("application/json", Some(Codec::Json)),
        ("application/json;charset=utf-8", Some(Codec::Json)),
        ("Application/JSON", Some(Codec::Json)),
        (" application/json ; x", Some(Codec::Json)),
        ("text/json", Some(Codec::Json)),
        ("application/x-neurosym-bincode", Some(Codec::Bincode)),
        ("application/x-neurosym-bincode;v1", Some(Codec::Bincode)),
        ("zenoh/bytes", None),
        ("", None),
        ("application/json5", None),
        ("application/jsonx", None),
        ("text/plain;application/json", None),
    ] {
        assert_eq!(Codec::from_encoding(encoding), codec, "{encoding:?}");
    }
}

#[test]
fn detect_prefers_the_encoding_then_sniffs() {
    // A known encoding wins over the payload's look.
    assert_eq!(Codec::detect("application/json", &[1, 2, 3]), Codec::Json);
    assert_eq!(Codec::detect(ENCODING_BINCODE, b"{}"), Codec::Bincode);
    // Unknown or default encoding: `{` after JSON whitespace means JSON.
    assert_eq!(Codec::detect("zenoh/bytes", b"{\"a\":1}"), Codec::Json);
    assert_eq!(Codec::detect("", b" \r\n\t{}"), Codec::Json);
    assert_eq!(Codec::detect("zenoh/bytes", &[1, 0, 0]), Codec::Bincode);
    assert_eq!(Codec::detect("", b"[1]"), Codec::Bincode);
    assert_eq!(Codec::detect("", b""), Codec::Bincode);
    assert_eq!(Codec::detect("", b"   "), Codec::Bincode);
}

#[test]
fn codecs_display_their_short_name() {
    assert_eq!(Codec::Json.to_string(), "json");
    assert_eq!(Codec::Bincode.to_string(), "bincode");
}

#[test]
fn errors_can_cross_threads_and_box_into_anyhow() {
    fn assert_error<T: std::error::Error + Send + Sync + 'static>() {}
    assert_error::<neurosym_proto::DecodeError>();
    assert_error::<neurosym_proto::EncodeError>();
}
