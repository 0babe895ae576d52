#!/usr/bin/env bash
# One command for the demo: builds wasm/www/pkg/ and serves wasm/www/ on
# http://127.0.0.1:8000/ (pass --port N to change it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash wasm/build.sh
exec cargo run -q -p td-transfer-wasm --example serve -- "$@"
