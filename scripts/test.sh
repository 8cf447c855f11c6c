#!/usr/bin/env bash
# The whole test suite, as CI runs it: system packages, formatting, lints, tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-system-deps.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
