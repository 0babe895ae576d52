#!/usr/bin/env bash
# Builds the demo's web package into wasm/www/pkg/ (the .wasm, its JS glue and the
# TypeScript declarations). Needs the wasm32-unknown-unknown target and the wasm-bindgen
# CLI at exactly the version of the crate's wasm-bindgen dependency (.ci/wasm.sh installs
# both). Then writes FILE.gz (gzip -9) next to every file the page loads, which the serve
# example sends to clients that accept gzip (it ignores a .gz older than its file).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -p td-transfer-wasm --target wasm32-unknown-unknown --profile wasm-release
wasm-bindgen --target web --out-dir wasm/www/pkg \
  target/wasm32-unknown-unknown/wasm-release/td_transfer_wasm.wasm
cp README.md wasm/www/pkg/README.md  # the page links to the measured results it quotes
for f in wasm/www/*.html wasm/www/*.js wasm/www/*.css wasm/www/pkg/*.js wasm/www/pkg/*.wasm; do
  gzip -9 -n -k -f "$f"
done
