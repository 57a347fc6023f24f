#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time and prints executions and
# findings. Usage: tests/fuzz/run.sh BUILD_DIR [SECONDS_PER_TARGET]
# Crashing inputs land in tests/fuzz/findings/<target>/; once fixed, copy them
# to tests/fuzz/regressions/<target>/ so that ctest (fuzz_regressions) keeps them.
set -uo pipefail
build="${1:?build dir with SPRUNG_FUZZ=ON}"
secs="${2:-60}"
here="$(cd "$(dirname "$0")" && pwd)"
for t in fuzz_units fuzz_csv fuzz_case fuzz_measurement fuzz_factor_sheet fuzz_mesh; do
  exe="$build/tests/fuzz/$t"
  [ -x "$exe" ] || { echo "$t: not built"; continue; }
  corpus="$(mktemp -d)"; findings="$here/findings/$t"; mkdir -p "$findings"
  [ -d "$here/regressions/$t" ] && cp "$here/regressions/$t"/* "$corpus"/ 2>/dev/null
  out="$("$exe" "$corpus" -max_total_time="$secs" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
         -artifact_prefix="$findings/" 2>&1)"
  execs="$(echo "$out" | grep -o 'stat::number_of_executed_units: [0-9]*' | grep -o '[0-9]*$')"
  [ -z "$execs" ] && execs="$(echo "$out" | grep -Eo '#[0-9]+' | tail -1 | tr -d '#')"
  crashes="$(ls "$findings" 2>/dev/null | wc -l)"
  echo "$t: ${execs:-?} executions in ${secs} s, ${crashes} findings"
  rm -rf "$corpus"
  [ "$crashes" -eq 0 ] && rmdir "$findings" 2>/dev/null
done
