//! Fuzz target: bytes as a model file through `Model::from_json`, then every method of an accepted model on a
//! small fixed take (a model that loads must never make detection panic).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    footplant_fuzz::model_bytes(data);
});
