//! What every fuzz target runs: the checks of `checks.rs` (shared with `tests/fuzz_regressions.rs`), each
//! input labelled "fuzz input" in assertion messages.

mod checks;

/// Read `data` as a file called `name` (the extension picks the reader), then detect, write and lock.
pub fn take_bytes(data: &[u8], name: &str) {
    checks::take_bytes(data, name, "fuzz input");
}

/// Parse `data` as a model file and detect with every method on a fixed take.
pub fn model_bytes(data: &[u8]) {
    checks::model_bytes(data, "fuzz input");
}
