#!/bin/sh
# Runs one libFuzzer target for a bounded time on its checked-in seed corpus, then once over the
# inputs of its past crashes (regressions/NAME); new inputs go to a scratch folder, never into the
# checked-in corpus. Exit status: the fuzzer's (non-zero on a crash, leak or timeout).
#   run_fuzzer.sh FUZZER_BINARY SOURCE_DIR NAME SECONDS [libFuzzer options...]
set -eu
binary=$1 source_dir=$2 name=$3 seconds=$4
shift 4
scratch=$(mktemp -d "${TMPDIR:-/tmp}/disktune-fuzz-$name.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
regressions="$source_dir/regressions/$name"
if [ -d "$regressions" ] && [ -n "$(ls -A "$regressions")" ]; then
  "$binary" "$regressions"/* >"$scratch/regressions.log" 2>&1 ||
    { cat "$scratch/regressions.log"; exit 1; }
fi
status=0
"$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -artifact_prefix="$scratch/" "$@" "$scratch" "$source_dir/corpus/$name" \
  >"$scratch/fuzz.log" 2>&1 || status=$?
tail -n 25 "$scratch/fuzz.log"
# A crash leaves its input in the scratch folder: show where it would go.
for crash in "$scratch"/crash-* "$scratch"/leak-* "$scratch"/timeout-*; do
  [ -e "$crash" ] || continue
  echo "run_fuzzer: $crash; add it to tests/fuzz/regressions/$name/ with a regression test"
  base64 "$crash" | head -c 4000
  exit 1
done
exit $status
