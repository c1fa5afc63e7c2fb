#!/usr/bin/env bash
# libFuzzer on the project's own parsers (tests/fuzz/fuzz_*.cpp), built with clang + ASan + UBSan
# in build-fuzz/ (only when this script runs; the tests do not need it).
#   bash scripts/fuzz.sh [SECONDS_PER_TARGET (default 60)] [TARGET...]
# Each target starts from its seeds (tests/fuzz/corpus/<target>/) and keeps what it finds new in
# build-fuzz/corpus/<target>/; a crash, leak, timeout or allocation over the limit is written to
# build-fuzz/findings/<target>/ and the script exits 1. Results: docs/fuzzing.md.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release \
  -DFACEREG_BUILD_FUZZERS=ON -DFACEREG_BUILD_TESTS=OFF -DFACEREG_BUILD_BENCH=OFF -DFACEREG_BUILD_BASELINES=OFF \
  "${launcher[@]}" >/dev/null
targets=("$@")
if ((${#targets[@]} == 0)); then
  for source in tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$source" .cpp)"); done
fi
nice cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]}" make_fuzz_seeds
[ -d tests/fuzz/corpus ] || build-fuzz/bin/make_fuzz_seeds tests/fuzz/corpus

export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
failed=0
for t in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$t findings=build-fuzz/findings/$t
  mkdir -p "$corpus" "$findings" "tests/fuzz/corpus/$t"
  log=build-fuzz/$t.log
  # 2 GB of memory, 10 s per input: a header that asks for more is a finding (unbounded allocation).
  if build-fuzz/bin/"$t" -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
      -artifact_prefix="$findings/" "$corpus" "tests/fuzz/corpus/$t" >"$log" 2>&1; then
    status=ok
  else
    status="FINDING (see $log, $findings/)"
    failed=1
  fi
  runs=$(grep -o 'Done [0-9]* runs' "$log" | grep -o '[0-9]*' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  echo "$t: ${runs} runs in ${seconds} s, coverage ${cov} edges, corpus $(ls "$corpus" | wc -l) + seeds $(ls "tests/fuzz/corpus/$t" | wc -l): $status"
done
exit $failed
