//! The log reader and the recovery on arbitrary bytes: an error or a result, never a panic, an
//! abort or an allocation beyond what the bytes allow; a recovered log reads back complete; a
//! read of one column, one row in N, is that slice of the full read; the N-trailer's chain
//! message reads the same way.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ttwr_sim::log::{ReadOptions, read_log, read_log_from};
use ttwr_sim::log::MAGIC;
use ttwr_sim::ntrailer::CHAIN_MESSAGE;

fuzz_target!(|data: &[u8]| {
    // Half the inputs get the magic, so that the walk goes past the first check.
    let mut bytes = Vec::with_capacity(data.len() + 8);
    if data.first().is_some_and(|b| b & 1 == 1) {
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&data[1..]);
    } else {
        bytes.extend_from_slice(data);
    }
    let read = read_log(&bytes);
    let every = u64::from(data.last().copied().unwrap_or(0) % 7) + 1;
    let options = ReadOptions::default().with_columns(&["x"]).and_then(|o| o.with_record_every(every));
    if let (Ok(full), Ok(options)) = (&read, options) {
        let some =
            read_log_from(std::io::Cursor::new(&bytes), &options).expect("a subset of a log that reads");
        let x: Vec<u64> = full.columns[1].iter().step_by(every as usize).map(|v| v.to_bits()).collect();
        assert_eq!(some.columns[0].iter().map(|v| v.to_bits()).collect::<Vec<_>>(), x);
    }
    let _ = read_log_from(std::io::Cursor::new(&bytes), &ReadOptions::of(CHAIN_MESSAGE));
    let mut out = std::io::Cursor::new(Vec::new());
    if let Ok(r) = ttwr_sim::log::recover_into(&bytes, &mut out) {
        let fixed = read_log(out.get_ref());
        if let Ok(orig) = read {
            let fixed = fixed.expect("a recovered ttwr log reads back");
            assert!(fixed.status.complete);
            assert_eq!(fixed.status.rows, orig.status.rows);
        }
        let _ = r;
    }
});
