#!/usr/bin/env bash
# Builds the demo's web package into wasm/www/pkg/ (the .wasm, its JS glue and the
# TypeScript declarations). Needs the wasm32-unknown-unknown target and the wasm-bindgen
# CLI at exactly the version of the crate's wasm-bindgen dependency (.ci/wasm.sh installs
# both).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -p td-transfer-wasm --target wasm32-unknown-unknown --profile wasm-release
wasm-bindgen --target web --out-dir wasm/www/pkg \
  target/wasm32-unknown-unknown/wasm-release/td_transfer_wasm.wasm
