#!/usr/bin/env bash
# Every test of the project: formatting, lints, unit + integration + property tests, and a lint of the Python
# bindings' Rust code. Run from the repository root:  bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets -- -D warnings
cargo clippy --features python --lib -- -D warnings
# Python (benchmark scripts): ruff, when installed (.ci/run installs it).
if python3 -m ruff --version >/dev/null 2>&1; then
  python3 -m ruff check benches
else
  echo "note: ruff not installed (python3 -m pip install ruff); Python lint skipped"
fi
mkdir -p target
log=target/test-output.txt
cargo test 2>&1 | tee "$log"
# One closing line over all test binaries (cargo prints one per binary, the last being the doc-tests').
awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
     END { printf "total: %d passed, %d failed\n", p, f }' "$log"
