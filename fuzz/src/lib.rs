//! What every fuzz target runs: the checks of `checks.rs` (shared with `tests/fuzz_regressions.rs`), each
//! input labelled "fuzz input" in assertion messages.

mod checks;

/// Read `data` as the file that take target `target` reads ([`checks::target_file_name`]: the name picks the
/// reader), then detect, write and lock.
pub fn take_target(data: &[u8], target: &str) {
    let name = checks::target_file_name(target)
        .unwrap_or_else(|| panic!("{target} is not a take target of checks::target_file_name"));
    checks::take_bytes(data, name, "fuzz input");
}

/// Parse `data` as a model file and detect with every method on a fixed take.
pub fn model_bytes(data: &[u8]) {
    checks::model_bytes(data, "fuzz input");
}
