//! The CRC-32 used by table images and link frames.

use crc::{CRC_32_ISO_HDLC, Crc, Digest};

/// CRC-32/ISO-HDLC (the zlib/Ethernet CRC: poly 0x04C11DB7 reflected,
/// init and xor-out 0xFFFFFFFF). `crc32(b"123456789") == 0xCBF43926`.
pub(crate) const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// CRC-32/ISO-HDLC of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC32.checksum(bytes)
}

/// A running CRC-32 digest.
pub(crate) type Crc32Digest = Digest<'static, u32>;

/// Start a running CRC-32 digest.
pub(crate) fn digest() -> Crc32Digest {
    CRC32.digest()
}

#[cfg(test)]
mod tests {
    #[test]
    fn check_value_matches_the_catalogue() {
        // Check value of CRC-32/ISO-HDLC from the CRC catalogue.
        assert_eq!(super::crc32(b"123456789"), 0xCBF4_3926);
    }
}
