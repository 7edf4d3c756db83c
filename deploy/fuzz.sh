#!/usr/bin/env bash
# Builds the libFuzzer binaries (tests/fuzz, clang++-14 with -fsanitize=fuzzer,address,undefined;
# only they and the libraries they reach, about 7 CPU-minutes) in their own build folder and
# runs each, one at a time, for SECONDS (default 60) from the committed corpus
# tests/fuzz/corpus/<target>. New inputs go to BUILD/fuzz-work/<target> (never into the
# repository); a crash, leak, sanitizer report, timeout or out-of-memory leaves its input in
# BUILD/fuzz-artifacts/ and makes this script exit 1. Prints one line per target with its
# executions. Usage:
#   deploy/fuzz.sh [SECONDS] [BUILD]        BUILD: default build-fuzz/ (or $DDSRL_FUZZ_BUILD_DIR)
# Needs Debian's clang-14, libclang-rt-14-dev and llvm-14 (deploy/setup.sh installs them).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
build="${2:-${DDSRL_FUZZ_BUILD_DIR:-$root/build-fuzz}}"
targets=(policy_file snapshot_file config env_trace experience sample_reply parameters control priorities learner_state gradient)
cxx="${CXX:-clang++-14}"
command -v "$cxx" >/dev/null || { echo "fuzz: no $cxx (Debian: apt-get install clang-14)" >&2; exit 1; }

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
# Build type Fuzz: no flags of its own, so the top CMakeLists.txt's DDSRL_FUZZ flags decide
# (-O1, line tables) and asserts stay on (no NDEBUG: Eigen's index checks are findings too); no
# -march=native, so that the sanitizers see plain code.
cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DDDSRL_FUZZ=ON -DDDSRL_BUILD_TESTS=ON -DDDSRL_NATIVE=OFF \
  -DCMAKE_BUILD_TYPE=Fuzz "${launcher[@]}" >/dev/null
# Only the fuzz binaries and the layers they reach, not the whole tree.
cmake --build "$build" -j 2 --target "${targets[@]/#/fuzz_}" >"$build/fuzz-build.log" 2>&1 ||
  { tail -40 "$build/fuzz-build.log" >&2; echo "fuzz: build failed (log: $build/fuzz-build.log)" >&2; exit 1; }

mkdir -p "$build/fuzz-artifacts"
failed=0
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
for t in "${targets[@]}"; do
  work="$build/fuzz-work/$t"
  mkdir -p "$work"
  log="$build/fuzz-work/$t.log"
  # One process at a time (the machine may be shared); 2 GB and 10 s per input are the limits
  # a real intake must stay within.
  if "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
      -artifact_prefix="$build/fuzz-artifacts/$t-" "$work" "$root/tests/fuzz/corpus/$t" >"$log" 2>&1; then
    status=ok
  else
    status=FAILED
    failed=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  printf '%-14s %-6s %12s executions in %s s, coverage %s edges, corpus %s files (log: %s)\n' \
    "$t" "$status" "$runs" "$seconds" "$cov" "$(ls "$work" | wc -l)" "$log"
  if [ "$status" = FAILED ]; then grep -m5 -E 'ERROR|SUMMARY|runtime error|Test unit written' "$log" >&2 || true; fi
done
exit "$failed"
