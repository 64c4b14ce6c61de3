//! Payloads as rmw_zenoh sends them: classic CDR (XCDR1) after a 4-byte encapsulation header
//! (`00 01 00 00` little-endian, `00 00 00 00` big-endian; alignment counts from the byte after
//! it). The body goes through serde (`cdr-encoding`); the header is ours.

use byteorder::{BigEndian, LittleEndian};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// The header rmw_zenoh writes on little-endian hosts (x86, ARM).
const LITTLE_ENDIAN_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a payload is not a message of the expected type.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// Shorter than the 4-byte header.
    #[error("the payload has {0} bytes, fewer than the 4-byte CDR header")]
    NoHeader(usize),
    /// A header other than plain CDR (e.g. parameter lists or XCDR2).
    #[error("the encapsulation {0:#04x}{1:02x} is not plain CDR (0x0000 or 0x0001)")]
    Encapsulation(u8, u8),
    /// The body does not decode as the type.
    #[error("the CDR body is not a {type_name}: {cause}")]
    Body {
        /// The expected type.
        type_name: &'static str,
        /// What the decoder said.
        cause: String,
    },
}

/// `message` as a CDR payload, little-endian, header included.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, cdr_encoding::Error> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(message)?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&LITTLE_ENDIAN_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Decodes a CDR payload of either byte order. Lengths in the payload never allocate more than
/// the payload could hold (serde's cautious size hints), so garbage fails without a large
/// allocation. Bytes after the message are ignored (writers may pad).
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let (header, body) = payload
        .split_first_chunk::<4>()
        .ok_or(CdrError::NoHeader(payload.len()))?;
    let decoded = match (header[0], header[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, BigEndian>(body),
        (a, b) => return Err(CdrError::Encapsulation(a, b)),
    };
    decoded.map(|(m, _)| m).map_err(|e| CdrError::Body {
        type_name: std::any::type_name::<T>().rsplit("::").next().unwrap_or(""),
        cause: e.to_string(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;
    use crate::msg::geometry::Point;
    use crate::msg::people::{People, Person};

    #[test]
    fn a_point_is_the_header_and_three_doubles() {
        let bytes = encode(&Point {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        })
        .unwrap();
        assert_eq!(bytes.len(), 28);
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        assert_eq!(&bytes[4..12], &1.0f64.to_le_bytes());
    }

    #[test]
    fn people_round_trip_and_big_endian_decodes() {
        let people = People {
            header: Default::default(),
            people: vec![Person {
                name: "p1".into(),
                reliability: 0.5,
                tags: vec!["a".into()],
                ..Default::default()
            }],
        };
        let bytes = encode(&people).unwrap();
        assert_eq!(decode::<People>(&bytes).unwrap(), people);
        let mut big = vec![0, 0, 0, 0];
        big.extend(cdr_encoding::to_vec::<People, BigEndian>(&people).unwrap());
        assert_eq!(decode::<People>(&big).unwrap(), people);
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        assert_eq!(decode::<People>(&[0, 1]), Err(CdrError::NoHeader(2)));
        assert!(matches!(
            decode::<People>(&[0, 3, 0, 0, 1]),
            Err(CdrError::Encapsulation(0, 3))
        ));
        // A sequence that claims four billion people in a 16-byte payload.
        let mut huge = vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0];
        huge.extend([0xff, 0xff, 0xff, 0xff]);
        assert!(matches!(
            decode::<People>(&huge),
            Err(CdrError::Body { .. })
        ));
        for len in 0..40 {
            let bytes: Vec<u8> = (0..len).map(|i| (i * 37 % 251) as u8).collect();
            let _ = decode::<People>(&bytes);
        }
    }
}
