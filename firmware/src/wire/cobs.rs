//! Consistent Overhead Byte Stuffing (Cheshire & Baker, "Consistent Overhead Byte
//! Stuffing", IEEE/ACM Trans. Networking 7(2), 1999).
//!
//! COBS rewrites a packet so that it contains no 0x00 byte; 0x00 then marks the end of
//! each packet on the wire, and a receiver that joins mid-stream or loses bytes
//! resynchronises at the next 0x00. The encoded packet is a chain of blocks, each a
//! code byte `c` (1..=255) followed by `c - 1` data bytes; a block with `c < 0xFF` stands
//! for its data followed by one 0x00 (dropped after the last block), a block with
//! `c == 0xFF` for 254 data bytes and no zero.
//!
//! **Overhead** (exact): an `n`-byte packet encodes to at most
//! [`max_encoded_len(n)`](max_encoded_len) = `n + max(1, ceil(n / 254))` bytes, plus the
//! 0x00 delimiter on the wire: one byte per started 254 bytes, reached when the packet
//! has no zero byte. The often-quoted `n + n / 254 + 1` is the same except that it is
//! one byte larger when `n` is a non-zero multiple of 254 (this encoder, like the
//! paper and the Wikipedia examples, ends a packet that ends in a full 0xFF block
//! without an extra empty block, and the decoder accepts both forms).
//!
//! Streaming: a receiver stores the bytes up to each 0x00 (at most `max_encoded_len`
//! of its largest packet; anything longer is not a valid packet and is dropped until
//! the next 0x00), then decodes them in place with [`decode_in_place`]; the decoded
//! packet is never longer than the encoded one, so no second buffer is needed. This is
//! what [`FrameDecoder`](super::frame::FrameDecoder) does.

/// The byte that ends every packet on the wire.
pub(crate) const DELIMITER: u8 = 0x00;

/// The largest COBS encoding of an `n`-byte packet, without the delimiter:
/// `n + max(1, ceil(n / 254))`.
pub(crate) const fn max_encoded_len(n: usize) -> usize {
    if n == 0 {
        1
    } else {
        n + n.div_ceil(254)
    }
}

/// Why COBS encoding or decoding failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CobsError {
    /// The output buffer is too small for the result.
    BufferTooSmall,
    /// A 0x00 byte inside an encoded packet (the delimiter must not be passed in).
    ZeroByte,
    /// A code byte announces more data bytes than the packet has left: the packet was
    /// cut short or a byte was corrupted.
    Truncated,
}

/// Encodes `src` into `dst` and returns the encoded length (at most
/// [`max_encoded_len`]`(src.len())`). The delimiter is not written: append
/// [`DELIMITER`] to send it. Fails with [`CobsError::BufferTooSmall`] when `dst` cannot
/// hold this particular encoding; `dst` is then partly written.
pub(crate) fn encode(src: &[u8], dst: &mut [u8]) -> Result<usize, CobsError> {
    // Index of the current block's code byte, the next free output byte, and the code
    // (1 + data bytes so far) of the current block.
    let mut code_at = 0usize;
    let mut out = 1usize;
    let mut code = 1u8;
    if dst.is_empty() {
        return Err(CobsError::BufferTooSmall);
    }
    for &b in src {
        if code == 0xFF {
            // A full block with more data behind it: close it, no implied zero.
            dst[code_at] = code;
            code_at = out;
            out += 1;
            code = 1;
            if code_at >= dst.len() {
                return Err(CobsError::BufferTooSmall);
            }
        }
        if b == 0 {
            dst[code_at] = code;
            code_at = out;
            out += 1;
            code = 1;
            if code_at >= dst.len() {
                return Err(CobsError::BufferTooSmall);
            }
        } else {
            let Some(slot) = dst.get_mut(out) else {
                return Err(CobsError::BufferTooSmall);
            };
            *slot = b;
            out += 1;
            code += 1;
        }
    }
    dst[code_at] = code;
    Ok(out)
}

/// Decodes one encoded packet (the bytes between two delimiters, without them) in
/// place and returns the decoded length, always less than `buf.len()`: on success
/// `buf[..len]` holds the decoded packet (the rest of `buf` is left in an unspecified
/// state). An empty `buf` decodes to an empty packet. The write position never passes
/// the read position, so this needs no second buffer.
pub(crate) fn decode_in_place(buf: &mut [u8]) -> Result<usize, CobsError> {
    let mut read = 0usize;
    let mut write = 0usize;
    while read < buf.len() {
        let code = buf[read];
        if code == 0 {
            return Err(CobsError::ZeroByte);
        }
        read += 1;
        let n = code as usize - 1;
        if read + n > buf.len() {
            return Err(CobsError::Truncated);
        }
        if buf[read..read + n].contains(&0) {
            return Err(CobsError::ZeroByte);
        }
        // write <= read - 1 here: each block shrinks by its code byte and grows by at
        // most the one implied zero, written only when another block follows.
        buf.copy_within(read..read + n, write);
        read += n;
        write += n;
        if code != 0xFF && read < buf.len() {
            buf[write] = 0;
            write += 1;
        }
    }
    Ok(write)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn enc(src: &[u8]) -> Vec<u8> {
        let mut out = std::vec![0u8; max_encoded_len(src.len())];
        let n = encode(src, &mut out).unwrap();
        out.truncate(n);
        out
    }

    fn dec(src: &[u8]) -> Result<Vec<u8>, CobsError> {
        let mut out = src.to_vec();
        let n = decode_in_place(&mut out)?;
        out.truncate(n);
        Ok(out)
    }

    /// The examples of the Wikipedia article "Consistent Overhead Byte Stuffing"
    /// (shown there with the trailing 0x00, which `encode` leaves to the caller).
    #[test]
    fn wikipedia_examples() {
        let seq = |a: u8, b: u8| -> Vec<u8> { (a..=b).collect() };
        let cat = |a: &[u8], b: &[u8]| -> Vec<u8> { [a, b].concat() };
        let cases: Vec<(Vec<u8>, Vec<u8>)> = std::vec![
            (std::vec![0x00], std::vec![0x01, 0x01]),
            (std::vec![0x00, 0x00], std::vec![0x01, 0x01, 0x01]),
            (
                std::vec![0x00, 0x11, 0x00],
                std::vec![0x01, 0x02, 0x11, 0x01]
            ),
            (
                std::vec![0x11, 0x22, 0x00, 0x33],
                std::vec![0x03, 0x11, 0x22, 0x02, 0x33]
            ),
            (
                std::vec![0x11, 0x22, 0x33, 0x44],
                std::vec![0x05, 0x11, 0x22, 0x33, 0x44]
            ),
            (
                std::vec![0x11, 0x00, 0x00, 0x00],
                std::vec![0x02, 0x11, 0x01, 0x01, 0x01]
            ),
            // 254 non-zero bytes: one full block, no trailing code byte.
            (seq(0x01, 0xFE), cat(&[0xFF], &seq(0x01, 0xFE))),
            // 0x00 then 254 non-zero bytes.
            (seq(0x00, 0xFE), cat(&[0x01, 0xFF], &seq(0x01, 0xFE))),
            // 255 non-zero bytes: a full block, then a block of one.
            (
                seq(0x01, 0xFF),
                cat(&cat(&[0xFF], &seq(0x01, 0xFE)), &[0x02, 0xFF])
            ),
            // 254 non-zero bytes then 0x00.
            (
                cat(&seq(0x02, 0xFF), &[0x00]),
                cat(&cat(&[0xFF], &seq(0x02, 0xFF)), &[0x01, 0x01])
            ),
            (
                cat(&seq(0x03, 0xFF), &[0x00, 0x01]),
                cat(&cat(&[0xFE], &seq(0x03, 0xFF)), &[0x02, 0x01])
            ),
        ];
        for (raw, encoded) in &cases {
            assert_eq!(&enc(raw), encoded, "encode {raw:02x?}");
            assert_eq!(&dec(encoded).unwrap(), raw, "decode {encoded:02x?}");
        }
        assert_eq!(enc(&[]), std::vec![0x01]);
        assert_eq!(dec(&[0x01]).unwrap(), Vec::<u8>::new());
        assert_eq!(dec(&[]).unwrap(), Vec::<u8>::new());
    }

    #[test]
    fn max_encoded_len_is_exact() {
        assert_eq!(max_encoded_len(0), 1);
        assert_eq!(max_encoded_len(1), 2);
        assert_eq!(max_encoded_len(44), 45);
        assert_eq!(max_encoded_len(253), 254);
        assert_eq!(max_encoded_len(254), 255);
        assert_eq!(max_encoded_len(255), 257);
        assert_eq!(max_encoded_len(508), 510);
        assert_eq!(max_encoded_len(509), 512);
        // Reached by zero-free packets.
        for n in [0usize, 1, 100, 253, 254, 255, 507, 508, 509, 1000] {
            let raw = std::vec![0x5Au8; n];
            assert_eq!(enc(&raw).len(), max_encoded_len(n), "n = {n}");
        }
    }

    #[test]
    fn encode_reports_small_buffers() {
        let raw = [1u8, 2, 0, 3];
        let need = enc(&raw).len();
        for len in 0..need {
            let mut out = std::vec![0u8; len];
            assert_eq!(encode(&raw, &mut out), Err(CobsError::BufferTooSmall));
        }
        let long = std::vec![7u8; 300];
        let mut out = std::vec![0u8; 301];
        assert_eq!(encode(&long, &mut out), Err(CobsError::BufferTooSmall));
    }

    #[test]
    fn decode_rejects_bad_packets() {
        assert_eq!(dec(&[0x00]), Err(CobsError::ZeroByte));
        assert_eq!(dec(&[0x03, 0x11, 0x00]), Err(CobsError::ZeroByte));
        assert_eq!(dec(&[0x05, 0x11, 0x22]), Err(CobsError::Truncated));
        assert_eq!(dec(&[0x02, 0x11, 0x05]), Err(CobsError::Truncated));
        let mut b = [0x03, 0x11, 0x00];
        assert_eq!(decode_in_place(&mut b), Err(CobsError::ZeroByte));
        let mut b = [0x05, 0x11];
        assert_eq!(decode_in_place(&mut b), Err(CobsError::Truncated));
        // A trailing empty block after a full one (other encoders emit it) is accepted.
        let mut with_tail = enc(&[9u8; 254]);
        with_tail.push(0x01);
        assert_eq!(dec(&with_tail).unwrap(), std::vec![9u8; 254]);
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 512,
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        /// Round trip, no zero in the output, and the length bound, with zero-heavy
        /// and zero-free inputs around the 254-byte block size.
        #[test]
        fn round_trip(raw in prop_oneof![
            proptest::collection::vec(any::<u8>(), 0..700),
            proptest::collection::vec(prop_oneof![Just(0u8), any::<u8>()], 0..600),
            proptest::collection::vec(1u8..=255, 240..520),
        ]) {
            let e = enc(&raw);
            prop_assert!(!e.contains(&0));
            prop_assert!(e.len() <= max_encoded_len(raw.len()));
            prop_assert_eq!(dec(&e).unwrap(), raw);
        }

        /// Arbitrary input never panics, and whatever decodes re-encodes to a packet
        /// that decodes the same.
        #[test]
        fn decode_arbitrary(src in proptest::collection::vec(any::<u8>(), 0..600)) {
            if let Ok(d) = dec(&src) {
                prop_assert!(d.len() < src.len().max(1));
                prop_assert_eq!(dec(&enc(&d)).unwrap(), d);
            }
        }
    }
}
