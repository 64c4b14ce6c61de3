#!/usr/bin/env bash
# Bounded fuzz run of every target in fuzz/ (cargo-fuzz, libFuzzer, AddressSanitizer, nightly):
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]
# default 120 s each, all targets: snapshot_json, snapshot_bincode, observation, qtc_params,
# model_file, ros2_cdr.
# The corpus grows in fuzz/corpus/<target>/ (kept in the repository); model_file is also seeded
# with the shipped model file and a released SGAN checkpoint (read in place, not copied in).
# A crash stops its target, leaves the input in fuzz/artifacts/<target>/ and makes the script
# exit 1: turn it into a regression test (proto/tests/fuzz_regressions.rs for the codecs,
# tests next to the loader for model files) before fixing it.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
cd "$ROOT/fuzz"
secs="${1:-120}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(snapshot_json snapshot_bincode observation qtc_params model_file ros2_cdr)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --version =0.13.2 --locked
export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-$ROOT/fuzz/target}"
export RAYON_NUM_THREADS=1
cargo +nightly fuzz build --release
status=0
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  extra=()
  max_len=65536
  if [ "$t" = model_file ]; then
    # Whole model files are 70-420 KB; let the fuzzer mutate them as they are.
    max_len=524288
    mkdir -p "$CARGO_TARGET_DIR/seeds/model_file"
    cp "$ROOT/models/default.safetensors" "$CARGO_TARGET_DIR/seeds/model_file/neurosym.safetensors" 2>/dev/null || true
    cp "$ROOT/data/sgan-released/sgan-20v-20/eth_8.safetensors" \
      "$CARGO_TARGET_DIR/seeds/model_file/sgan-released.safetensors" 2>/dev/null || true
    extra=("$CARGO_TARGET_DIR/seeds/model_file")
  fi
  echo "=== fuzz $t for ${secs}s (corpus: $(ls "corpus/$t" | wc -l) inputs)"
  if ! cargo +nightly fuzz run --release "$t" "corpus/$t" "${extra[@]}" -- \
      -max_total_time="$secs" -max_len="$max_len" -rss_limit_mb=2048 -malloc_limit_mb=1024 \
      -timeout=10 -print_final_stats=1 2>&1 | tail -20; then
    echo "=== $t: FAILED (see fuzz/artifacts/$t)"; status=1
  fi
  # The run may exit 0 on a crash when piped; check the artifacts too.
  if compgen -G "artifacts/$t/*" >/dev/null; then echo "=== $t: artifacts: $(ls "artifacts/$t")"; status=1; fi
done
exit $status
