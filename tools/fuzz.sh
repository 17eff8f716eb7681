#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz, -DVSEG_FUZZ=ON with clang) when needed and runs
# each for SECONDS (default 60), one fuzzer process at a time under nice -n 19. Two instances
# with disjoint harness lists may run side by side (one per core).
#
#   tools/fuzz.sh [SECONDS] [HARNESS...]     e.g. tools/fuzz.sh 300 nifti nrrd
#   tools/fuzz.sh 0 [HARNESS...]             no fuzzing: only merge and trim the corpora
#   tools/fuzz.sh --table                    per-harness totals of every run logged so far
#
# Corpora: each harness starts from tests/fuzz/corpus/<reader>/ (committed: the seeds of
# make_fuzz_corpus and a few KB of small inputs found by earlier runs) plus a working corpus
# in $BUILD/fuzz/work/<reader>/ (not committed) that keeps what the fuzzer found. After the
# run both are minimised with -merge=1; see the end of the loop for what gets committed.
# A crash, leak, timeout or out-of-memory input is kept in $BUILD/fuzz/artifacts/<reader>/
# and the script goes on with the next harness; its exit code is 1 when anything was found.
# Every run appends one line to tests/fuzz/runs.tsv (date, harness, seconds fuzzed,
# executions, coverage edges, features, corpus files, findings); `--table` sums them.
#
# The script runs in a session of its own whose autogroup is at nice 19 (below), so that the
# fuzzers yield to work in other sessions too.
# Environment: VSEG_FUZZ_BUILD (default <repo>/build-fuzz), FUZZ_RSS_MB (default 1024),
# FUZZ_TIMEOUT (seconds per input, default 10), FUZZ_CORPUS_KB and FUZZ_CORPUS_FILES (the
# committed corpus per reader, default 8 KB and 50 files).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${VSEG_FUZZ_BUILD:-$here/build-fuzz}"
fuzzdir="$here/tests/fuzz"
runs="$fuzzdir/runs.tsv"

if [[ "${1:-}" == "--table" ]]; then
  [[ -f "$runs" ]] || { echo "no runs logged yet ($runs)"; exit 0; }
  # Seconds and executions add up over runs; coverage is that of the latest run, which
  # starts from the merged corpus of all earlier ones.
  awk -F'\t' '!/^#/ { s[$2] += $3; e[$2] += $4; c[$2] = $5; f[$2] += $8; if (!($2 in seen)) { seen[$2] = 1; order[++n] = $2 } }
    END { printf "| harness | seconds | executions | cov (edges) | findings |\n|---|---:|---:|---:|---:|\n";
          for (i = 1; i <= n; ++i) { h = order[i]; printf "| fuzz_%s | %d | %d | %d | %d |\n", h, s[h], e[h], c[h], f[h] } }' "$runs"
  exit 0
fi

# A session of its own, its autogroup at nice 19: the kernel shares the CPU between autogroups
# (one per session) before it looks at nice, so a nice-19 fuzzer in the caller's session still
# took one of the two cores from a benchmark started in another session (2026-12-24: a 2-thread
# loop ran at one thread's speed beside two fuzzers). VSEG_FUZZ_SAME_SESSION=1 keeps the caller's.
if [[ -z "${VSEG_FUZZ_SAME_SESSION:-}" && -z "${VSEG_FUZZ_OWN_SESSION:-}" ]] && command -v setsid >/dev/null; then
  VSEG_FUZZ_OWN_SESSION=1 exec setsid --wait "$0" "$@"
fi
if [[ -n "${VSEG_FUZZ_OWN_SESSION:-}" && -w /proc/self/autogroup ]]; then
  echo 19 > /proc/self/autogroup 2>/dev/null || true
fi

seconds="${1:-60}"
shift || true
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: tools/fuzz.sh [SECONDS] [HARNESS...] | --table" >&2; exit 2; }

# ---- build (only what is missing or stale; cmake decides) ----------------------------------
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  CC=clang CXX=clang++ cmake -S "$here" -B "$build" -DVSEG_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DVSEG_BUILD_TESTS=OFF -DVSEG_BUILD_BENCH=OFF >/dev/null
fi
# Two instances side by side share the build folder: one builds at a time (flock), the other
# waits and then finds nothing to do.
mkdir -p "$build"
if command -v flock >/dev/null; then
  flock "$build/.build.lock" nice -n 10 cmake --build "$build" -j2 --target fuzz_all make_fuzz_corpus >/dev/null
else
  nice -n 10 cmake --build "$build" -j2 --target fuzz_all make_fuzz_corpus >/dev/null
fi

harnesses=("$@")
if [[ ${#harnesses[@]} -eq 0 ]]; then
  for src in "$fuzzdir"/fuzz_*.cpp; do
    name="$(basename "$src" .cpp)"
    harnesses+=("${name#fuzz_}")
  done
fi

# The seeds (small valid files of every format), regenerated each time, in a folder of this
# process's own so that two instances (disjoint harness lists, one per core) can run at once.
seeds="$build/fuzz/seeds.$$"
rm -rf "$seeds"
trap 'rm -rf "$seeds"' EXIT
"$build/fuzz/make_fuzz_corpus" "$seeds"

[[ -f "$runs" ]] || printf '#date\tharness\tseconds\texecutions\tcov\tft\tcorpus_files\tfindings\n' >"$runs"
found=0
for h in "${harnesses[@]}"; do
  bin="$build/fuzz/fuzz_$h"
  [[ -x "$bin" ]] || { echo "fuzz.sh: no harness fuzz_$h" >&2; exit 2; }
  corpus="$fuzzdir/corpus/$h"
  work="$build/fuzz/work/$h"
  art="$build/fuzz/artifacts/$h"
  logs="$build/fuzz/logs/$h"
  mkdir -p "$corpus" "$work" "$art" "$logs"
  [[ -n "$(ls -A "$corpus")" ]] || cp "$seeds/$h"/* "$corpus"/
  dict=()
  [[ -f "$fuzzdir/dict/$h.dict" ]] && dict=(-dict="$fuzzdir/dict/$h.dict")
  before="$(ls -A "$art" | wc -l)"
  if ((seconds > 0)); then
    echo "== fuzz_$h: ${seconds} s"
    # -jobs=1 -workers=1: one fuzzing process, its output in fuzz-0.log of the working folder.
    t0="$(date +%s)"
    (cd "$logs" && rm -f fuzz-0.log &&
      nice -n 19 "$bin" "$work" "$corpus" "${dict[@]}" -max_total_time="$seconds" -jobs=1 -workers=1 \
        -rss_limit_mb="${FUZZ_RSS_MB:-1024}" -timeout="${FUZZ_TIMEOUT:-10}" -print_final_stats=1 \
        -artifact_prefix="$art/" >/dev/null 2>&1) || true
    elapsed=$(($(date +%s) - t0))  # shorter than asked when the fuzzer stopped at a finding
    log="$logs/fuzz-0.log"
    cp "$log" "$logs/$(date -u +%Y%m%dT%H%M%S).log"
    execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)"
    cov="$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')"
    ft="$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')"
    after="$(ls -A "$art" | wc -l)"
    new=$((after - before))
  fi
  # Minimise: the smallest subset of (committed + found) with the same coverage goes to the
  # working folder (kept, uncommitted, for the next run); the committed folder gets the
  # seeds plus the smallest of those entries, up to FUZZ_CORPUS_KB (default 8) and
  # FUZZ_CORPUS_FILES (default 50) per reader.
  merged="$build/fuzz/merge/$h"
  rm -rf "$merged" && mkdir -p "$merged"
  if (cd "$logs" && nice -n 19 "$bin" -merge=1 "$merged" "$corpus" "$work" -rss_limit_mb="${FUZZ_RSS_MB:-1024}" \
      -timeout="${FUZZ_TIMEOUT:-10}" >/dev/null 2>&1); then
    rm -rf "$work" && mv "$merged" "$work"
    rm -f "$corpus"/*
    cp "$seeds/$h"/* "$corpus"/
    # merge names entries by the SHA-1 of their bytes: drop the seeds' own copies.
    for s in "$seeds/$h"/*; do rm -f "$work/$(sha1sum "$s" | cut -d' ' -f1)"; done
    budget=$((${FUZZ_CORPUS_KB:-8} * 1024))
    used="$(cat "$corpus"/* | wc -c)"
    count="$(ls -A "$corpus" | wc -l)"
    while read -r size f; do
      ((used + size <= budget && count < ${FUZZ_CORPUS_FILES:-50})) || break
      count=$((count + 1))
      cp "$work/$f" "$corpus/"
      used=$((used + size))
    done < <(cd "$work" && find . -maxdepth 1 -type f -printf '%s %f\n' | sort -n)
  fi
  files="$(ls -A "$corpus" | wc -l)"
  if ((seconds == 0)); then
    echo "== fuzz_$h: committed corpus $files files ($(cat "$corpus"/* | wc -c) bytes), working corpus $(ls -A "$work" | wc -l) files"
    continue
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$h" "$elapsed" "${execs:-0}" "${cov:-0}" "${ft:-0}" \
    "$files" "$new" >>"$runs"
  echo "   executions ${execs:-?}, cov ${cov:-?}, ft ${ft:-?}, committed corpus $files files ($(cat "$corpus"/* | wc -c) bytes; working corpus $(ls -A "$work" | wc -l) files), findings $new"
  if [[ $new -gt 0 ]]; then
    found=1
    ls -1 "$art" | tail -n "$new" | sed "s|^|   finding: $art/|"
  fi
done
exit $found
