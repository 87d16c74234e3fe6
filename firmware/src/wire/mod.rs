//! Serial wire formats: how samples get from a device into vestib.
//!
//! Two formats, both read one byte at a time with fixed memory, both robust to what a
//! serial line does (joining mid-stream, lost or corrupted bytes, boot messages):
//!
//! - [`frame`]: the binary sample frame, for firmware written for vestib. Fixed layout
//!   (documented as a table there), CRC-32C protected, COBS delimited by 0x00. 34 bytes per accelerometer sample, 46 with a gyroscope.
//!   [`FrameDecoder`] resynchronises at every delimiter and counts what it dropped.
//! - [`csv_line`]: the `t,ax,ay,az[,gx,gy,gz]` text lines that hobby and lab devices
//!   print. [`CsvLineParser`] classifies each line as a sample, a header or a stray line.
//!
//! Neither ever stops the stream: a bad packet or line is reported, counted and
//! skipped, and the next good one decodes.
//!
//! ## Memory
//!
//! | item                         | 64-bit host | 32-bit MCU (thumbv7em) |
//! |------------------------------|------------:|-----------------------:|
//! | [`FrameDecoder`]             | 96 bytes    | 88 bytes               |
//! | [`CsvLineParser<128>`]       | 168 bytes   | 160 bytes              |
//! | CRC table (flash, `const`)   | 1024 bytes  | 1024 bytes             |
//!
//! The 32-bit numbers are checked when the crate is built for a 32-bit target, the
//! host ones by a unit test.

mod cobs;
mod crc;
pub mod csv_line;
pub mod frame;

pub use csv_line::{CsvLineParser, CsvSample, CsvStats, LineEvent};
pub use frame::{
    encode_frame, seq_gap, FrameDecoder, FrameError, FrameStats, SampleFrame, MAX_ENCODED_LEN,
};

// The documented sizes on 32-bit targets, checked by every embedded build.
#[cfg(target_pointer_width = "32")]
const _: () = {
    assert!(core::mem::size_of::<FrameDecoder>() == 88);
    assert!(core::mem::size_of::<CsvLineParser<128>>() == 160);
};

#[cfg(test)]
mod memory_docs {
    //! The byte counts written in the docs, on the (64-bit) host.
    use super::*;
    use core::mem::size_of;

    #[test]
    fn documented_sizes_hold() {
        std::println!(
            "frame decoder {} csv<128> {} csv<64> {}",
            size_of::<FrameDecoder>(),
            size_of::<CsvLineParser<128>>(),
            size_of::<CsvLineParser<64>>()
        );
        assert_eq!(size_of::<usize>(), 8, "these numbers are for a 64-bit host");
        assert_eq!(size_of::<FrameDecoder>(), 96);
        assert_eq!(size_of::<CsvLineParser<128>>(), 128 + 40);
        assert_eq!(size_of::<CsvLineParser<64>>(), 64 + 40);
        assert_eq!(size_of::<SampleFrame>(), 48);
    }
}
