#!/usr/bin/env bash
# Install what is missing, build, fetch the sample CT, run every test.
#   bash scripts/run_tests.sh [--sanitize]
# --sanitize (.ci/run passes it) then builds the tests and the CLI again with AddressSanitizer +
# UndefinedBehaviorSanitizer in build-asan/ (no benchmarks, no PCL baselines) and runs the suite
# there; any finding, in a test or in a CLI it runs, aborts that process and fails its test.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitize=0
for arg in "$@"; do
  case "$arg" in
    --sanitize) sanitize=1 ;;
    *) echo "usage: $0 [--sanitize]" >&2; exit 2 ;;
  esac
done
bash scripts/setup.sh
bash scripts/fetch_sample.sh
ctest --test-dir build --output-on-failure -j"$(nproc)" --timeout 900
((sanitize)) || exit 0

# Left to the normal pass: the PCL baselines and their bench (Baselines.*, BenchCli.*: not built
# here, third-party code, 200 s), and the page rendered in headless Chromium (27 s; the report
# itself is built and checked by the other ReportCli tests here).
slow='^ReportCli\.AcceptedAndRefusedPagesInChromium$'
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DFACEREG_SANITIZE=ON \
  -DFACEREG_BUILD_BENCH=OFF -DFACEREG_BUILD_BASELINES=OFF "${launcher[@]}" >/dev/null
cmake --build build-asan -j"$(nproc)" --target facereg_tests
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" --timeout 1800 -E "$slow"
