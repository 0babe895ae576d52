#!/usr/bin/env bash
# The wasm crate's CI: installs what it needs, builds the web package, runs the
# wasm-bindgen-test unit tests under Node and the demo's end-to-end test in headless
# Chromium, and prints the .wasm size. A step whose installation fails is skipped with a
# loud SKIPPED line (and listed again at the end); a failing build or test fails the script.
set -uo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
skipped=()
step() { printf '\n=== wasm: %s\n' "$*"; }
skip() { printf '\n!!!!!!!! SKIPPED: %s !!!!!!!!\n' "$*" >&2; skipped+=("$*"); }
die() { printf '\n######## FAILED: %s ########\n' "$*" >&2; exit 1; }

version=$(sed -n 's/^wasm-bindgen = "=\([0-9.]*\)".*/\1/p' wasm/Cargo.toml)
[ -n "$version" ] || die "no exact wasm-bindgen version in wasm/Cargo.toml"

step "toolchain: wasm32-unknown-unknown target, wasm-bindgen-cli $version"
have_target=1
if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown || have_target=0
fi
have_cli=1
if [ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $version" ]; then
  echo "installing wasm-bindgen-cli $version (about 3.5 minutes)"
  cargo install wasm-bindgen-cli --version "$version" || have_cli=0
fi
command -v wasm-bindgen-test-runner >/dev/null || have_cli=0

if [ "$have_target" = 0 ]; then
  skip "the wasm build and every wasm test (rustup target add wasm32-unknown-unknown failed)"
else
  step "clippy for wasm32"
  cargo clippy -p td-transfer-wasm --target wasm32-unknown-unknown --all-targets -- -D warnings \
    || die "clippy (wasm32)"
  if [ "$have_cli" = 0 ]; then
    skip "wasm-bindgen (pkg), the Node unit tests and the Chromium e2e test (cargo install wasm-bindgen-cli $version failed)"
  else
    step "build the web package (wasm/www/pkg)"
    bash wasm/build.sh || die "wasm build"
    wasm=wasm/www/pkg/td_transfer_wasm_bg.wasm
    raw=$(stat -c %s "$wasm")
    gz=$(gzip -9 -c "$wasm" | wc -c)
    printf 'wasm size: %s bytes raw, %s bytes gzipped (gzip -9): %s\n' "$raw" "$gz" "$wasm"
    # wasm/README.md states the size; fail when it is more than 10 % off (stale).
    doc=$(grep -o '\*\*[0-9,]* bytes raw, [0-9,]* bytes gzipped\*\*' wasm/README.md | tr -d '*,')
    doc_raw=$(echo "$doc" | awk '{print $1}')
    doc_gz=$(echo "$doc" | awk '{print $4}')
    [ -n "$doc_raw" ] && [ -n "$doc_gz" ] || die "wasm/README.md states no size (**N bytes raw, M bytes gzipped**)"
    for pair in "$raw $doc_raw raw" "$gz $doc_gz gzipped"; do
      set -- $pair
      [ $(( ($1 - $2) * 10 )) -le "$2" ] && [ $(( ($2 - $1) * 10 )) -le "$2" ] \
        || die "wasm/README.md says $2 bytes $3, the build is $1 (more than 10 % off: update the README)"
    done
    echo "wasm/README.md's size ($doc_raw raw, $doc_gz gzipped) is within 10 % of the build"
    ls wasm/www/pkg/td_transfer_wasm.d.ts >/dev/null || die "no TypeScript declarations"

    step "wasm-bindgen-test unit tests under Node"
    CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner \
      cargo test -p td-transfer-wasm --target wasm32-unknown-unknown --tests \
      || die "wasm unit tests"

    step "end-to-end test in headless Chromium"
    have_chromium=1
    if ! [ -x /usr/bin/chromium ]; then
      { apt-get install -y chromium || { apt-get update && apt-get install -y chromium; }; } \
        >/tmp/wasm-ci-apt.log 2>&1 || have_chromium=0
    fi
    have_npm=1
    (cd wasm/e2e && npm ci --no-audit --no-fund) || have_npm=0
    if [ "$have_chromium" = 0 ]; then
      skip "the Chromium e2e test (apt-get install chromium failed, see /tmp/wasm-ci-apt.log)"
    elif [ "$have_npm" = 0 ]; then
      skip "the Chromium e2e test (npm ci in wasm/e2e failed)"
    else
      cargo build -q -p td-transfer-wasm --example serve || die "serve example build"
      # The issue's check: frame rate over the last minute of a 3-minute max-speed run
      # against the first (E2E_FPS_SECONDS=45 for a quicker local run).
      (cd wasm/e2e && E2E_FPS_SECONDS="${E2E_FPS_SECONDS:-180}" \
        SERVE_BIN="$PWD/../../target/debug/examples/serve" node e2e.mjs) \
        || die "Chromium e2e test"
      echo "screenshots (CI artefacts): target/wasm-e2e-{mc,keepaway}-{1280x800,390x844}.png"
    fi
  fi
fi

printf '\n=== wasm: done in %s s\n' "$(( $(date +%s) - start ))"
if [ ${#skipped[@]} -gt 0 ]; then
  printf '!!!!!!!! SKIPPED STEPS:\n' >&2
  printf '  - %s\n' "${skipped[@]}" >&2
fi
