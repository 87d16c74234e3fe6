//! CRC-32C (Castagnoli): the checksum of the binary sample frame.
//!
//! Parameters (the `CRC-32/ISCSI` entry of Greg Cook's CRC catalogue): polynomial
//! 0x1EDC6F41, processed reflected (LSB first) as 0x82F63B78, initial value and final
//! XOR 0xFFFFFFFF, check value `crc32c(b"123456789") == 0xE3069283`. It is the CRC of
//! iSCSI, SCTP, ext4 and Btrfs, so every language has an implementation (`crc32c` in
//! Python, `crc32c` or `crc` in Rust, `hash/crc32` with `crc32.Castagnoli` in Go), and
//! it has a better Hamming distance than CRC-32/ISO-HDLC for frames of this size
//! (Castagnoli et al. 1993; Koopman 2002).
//!
//! Table-driven, one byte per step: the 256-entry `u32` table is built at compile time
//! by a `const fn`, so it costs **1 KiB of flash** (1024 bytes) and no RAM or start-up
//! time.

/// The CRC-32C polynomial 0x1EDC6F41, bit-reversed for LSB-first processing.
pub(crate) const CRC32C_POLY_REFLECTED: u32 = 0x82F6_3B78;

/// `crc32c(b"123456789")`: the catalogue's check value.
pub(crate) const CRC32C_CHECK: u32 = 0xE306_9283;

/// CRC of every single byte value: `TABLE[i]` is the CRC register after shifting the
/// byte `i` through eight steps. 1024 bytes of flash.
const TABLE: [u32; 256] = build_table();

const fn build_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ CRC32C_POLY_REFLECTED
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
}

/// Runs `data` through the raw register `state` (no initial value, no final XOR).
const fn update_register(mut state: u32, data: &[u8]) -> u32 {
    let mut i = 0;
    while i < data.len() {
        state = (state >> 8) ^ TABLE[((state ^ data[i] as u32) & 0xFF) as usize];
        i += 1;
    }
    state
}

/// CRC-32C of `data` in one call. `const`, so it also works on constants.
pub(crate) const fn crc32c(data: &[u8]) -> u32 {
    !update_register(!0, data)
}

// The catalogue check value, verified by every build, embedded ones included.
const _: () = assert!(crc32c(b"123456789") == CRC32C_CHECK);

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit-at-a-time reference, straight from the definition.
    fn crc32c_bitwise(data: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in data {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ CRC32C_POLY_REFLECTED
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    #[test]
    fn check_value() {
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        assert_eq!(crc32c(b""), 0);
    }

    /// Known answers from RFC 3720 (iSCSI) appendix B.4.
    #[test]
    fn rfc3720_vectors() {
        assert_eq!(crc32c(&[0u8; 32]), 0x8A91_36AA);
        assert_eq!(crc32c(&[0xFFu8; 32]), 0x62A8_AB43);
        let inc: std::vec::Vec<u8> = (0u8..32).collect();
        assert_eq!(crc32c(&inc), 0x46DD_794E);
        let dec: std::vec::Vec<u8> = (0u8..32).rev().collect();
        assert_eq!(crc32c(&dec), 0x113F_DB5C);
    }

    #[test]
    fn table_matches_bitwise() {
        // 0x80 reaches the low bit after seven shifts, so one XOR with the polynomial.
        assert_eq!(TABLE[0x80], CRC32C_POLY_REFLECTED);
        assert_eq!(TABLE[0], 0);
        let data: std::vec::Vec<u8> = (0..1000u32).map(|i| (i * 7 + i / 3) as u8).collect();
        assert_eq!(crc32c(&data), crc32c_bitwise(&data));
    }
}
