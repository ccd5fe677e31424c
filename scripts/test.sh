#!/usr/bin/env bash
# Every test of the project: formatting, lints, unit + integration + property tests, and a build of the
# Python bindings' Rust code. Run from the repository root:  bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets -- -D warnings
cargo clippy --features python --lib -- -D warnings
cargo test
