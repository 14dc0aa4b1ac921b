//! The scenario TOML parser on arbitrary text: an error or a valid scenario that survives a
//! round trip through TOML, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ttwr_sim::Scenario;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = Scenario::from_toml(&text) {
        let again = s.to_toml().expect("a valid scenario prints");
        let back = Scenario::from_toml(&again).expect("a printed scenario parses");
        assert_eq!(back.to_toml().ok(), Some(again));
    }
});
