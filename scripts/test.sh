#!/usr/bin/env bash
# Every test of the project: formatting, lints, the import layers (scripts/check_layers.py), unit + integration
# + property tests, the Python wheel and its stubs, the Blender add-on under PyPI bpy 4.2 / 4.5 / 5.0 and
# Debian's blender binary, the batch script and the extension zip (scripts/test_python.sh). Run from the
# repository root:  bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --check
cargo clippy --all-targets -- -D warnings
cargo clippy --features python --lib -- -D warnings
# Python (benchmark scripts): ruff, when installed (.ci/run installs it).
if python3 -m ruff --version >/dev/null 2>&1; then
  python3 -m ruff check benches addon blender_scripts tests fuzz scripts
  python3 -m ruff format --check addon blender_scripts tests footplant.pyi
else
  echo "note: ruff not installed (python3 -m pip install ruff); Python lint skipped"
fi
# The engine's rooms import only downward, with no import circle (issue 19).
python3 scripts/check_layers.py
mkdir -p target
log=target/test-output.txt
rc=0
cargo test 2>&1 | tee "$log" || rc=1
: > target/python-results.txt
if [ "${FOOTPLANT_SKIP_PYTHON:-0}" != 1 ]; then
  bash scripts/test_python.sh || rc=1
fi
# Fuzz smoke: every cargo-fuzz target built (release, ASan) and run for FOOTPLANT_FUZZ_SECONDS (default 20) over
# its seeds, so the fuzz crate (outside the workspace) cannot rot and a quick finding fails the run. The real
# runs are 600 s per target (docs/reliability.md). Needs the nightly toolchain and cargo-fuzz (.ci/run installs
# it when nightly is there); skipped with a note otherwise, or with FOOTPLANT_FUZZ_SECONDS=0.
fuzz_secs=${FOOTPLANT_FUZZ_SECONDS:-20}
if [ "$fuzz_secs" = 0 ]; then
  echo "note: fuzz smoke skipped (FOOTPLANT_FUZZ_SECONDS=0)"
elif cargo +nightly --version >/dev/null 2>&1 && cargo fuzz --version >/dev/null 2>&1; then
  if SECONDS_PER_TARGET=$fuzz_secs FUZZ_STRICT=1 bash fuzz/run.sh; then
    echo "fuzz: ok" | tee -a target/python-results.txt
  else
    echo "fuzz: FAILED" | tee -a target/python-results.txt
    rc=1
  fi
else
  echo "note: nightly toolchain or cargo-fuzz missing (cargo install cargo-fuzz); fuzz smoke skipped"
fi
# One closing line over all test binaries (cargo prints one per binary, the last being the doc-tests') and
# every pytest suite.
awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
     /^pytest\[/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^(failed|errors?)/) f += $i } }
     END { printf "total: %d passed, %d failed\n", p, f }' "$log" target/python-results.txt
exit $rc
