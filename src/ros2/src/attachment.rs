//! The attachment every rmw_zenoh publication carries (33 bytes: zenoh-ext serialization of
//! `(i64 sequence number, i64 source timestamp in ns, [u8; 16] GID)`, the array with its VarInt
//! length 16). A ROS subscriber drops a sample without it.

/// The attachment's length.
pub const LEN: usize = 33;
/// The VarInt length of the GID array.
const GID_LEN_PREFIX: u8 = 16;

/// The fields of one attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// The publisher's message counter, from 1.
    pub sequence_number: i64,
    /// Wall clock at publication, ns since the UNIX epoch.
    pub source_timestamp: i64,
    /// The publisher's GID.
    pub gid: [u8; 16],
}

impl Attachment {
    /// The 33 bytes.
    pub fn encode(&self) -> [u8; LEN] {
        let mut out = [0u8; LEN];
        out[..8].copy_from_slice(&self.sequence_number.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp.to_le_bytes());
        out[16] = GID_LEN_PREFIX;
        out[17..].copy_from_slice(&self.gid);
        out
    }

    /// Reads an attachment; `None` when it is not the 33-byte format.
    pub fn decode(bytes: &[u8]) -> Option<Self> {
        let bytes: &[u8; LEN] = bytes.try_into().ok()?;
        if bytes[16] != GID_LEN_PREFIX {
            return None;
        }
        let (seq, rest) = bytes.split_first_chunk::<8>()?;
        let (ts, rest) = rest.split_first_chunk::<8>()?;
        Some(Self {
            sequence_number: i64::from_le_bytes(*seq),
            source_timestamp: i64::from_le_bytes(*ts),
            gid: rest[1..].try_into().ok()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_is_seq_stamp_length_gid() {
        let a = Attachment {
            sequence_number: 1,
            source_timestamp: 0x0102_0304_0506_0708,
            gid: [7; 16],
        };
        let bytes = a.encode();
        assert_eq!(&bytes[..8], &[1, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(&bytes[8..16], &[8, 7, 6, 5, 4, 3, 2, 1]);
        assert_eq!(bytes[16], 0x10);
        assert_eq!(Attachment::decode(&bytes), Some(a));
        assert_eq!(Attachment::decode(&bytes[..32]), None);
        let mut wrong = bytes;
        wrong[16] = 15;
        assert_eq!(Attachment::decode(&wrong), None);
    }
}
