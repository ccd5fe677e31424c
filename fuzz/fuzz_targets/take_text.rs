//! Fuzz target: bytes as a `.txt` take through `take::read_bytes`, then detection, outputs and locking
//! when the read succeeds (see fuzz/src/checks.rs for the invariants checked).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    footplant_fuzz::take_target(data, "take_text");
});
