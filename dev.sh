#!/usr/bin/env bash
# The README's two commands:
#   ./dev.sh demo   installs missing Debian packages (or says which), builds, runs the demo
#   ./dev.sh test   installs missing Debian packages (or says which), builds, runs every test
# Both build with CMake presets: `release` (build/release) and, for tests, also `fuzz`
# (build/fuzz: clang libFuzzer targets, run for a bounded time each), `tsan` (build/tsan:
# ThreadSanitizer over the threaded parts: log writer, hub, launcher, plug-in host) and
# `asan` (build/asan: Debug at -O1 with AddressSanitizer and UndefinedBehaviorSanitizer).
# Every preset builds each target as one translation unit (CMakePresets.json's `unity`),
# half the compile time of file by file; -DCMAKE_UNITY_BUILD=OFF gives file by file.
set -euo pipefail
cd "$(dirname "$0")"

usage() { echo "usage: ./dev.sh demo | test" >&2; exit 2; }
[ $# -ge 1 ] || usage

./setup.sh "$1"

jobs=$(nproc 2>/dev/null || echo 2)
# configure PRESET [cmake -D… settings]: CI=true makes warnings errors (STYLE.md §20).
configure() {
  local preset=$1
  shift
  local extra=("$@")
  if [ -n "${CI:-}" ]; then extra+=(-DOMNI_WARNINGS_AS_ERRORS=ON); fi
  cmake --preset "$preset" "${extra[@]}" >/dev/null
}
# configure_and_build PRESET [cmake -D… settings] [-- build targets]
configure_and_build() {
  local preset=$1
  shift
  local extra=() targets=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do extra+=("$1"); shift; done
  if [ $# -gt 0 ]; then shift; targets=(--target "$@"); fi
  configure "$preset" "${extra[@]}"
  cmake --build --preset "$preset" -j "$jobs" "${targets[@]}"
}
# run_idle COMMAND…: at idle priority (SCHED_IDLE), or at the lowest nice level where that
# policy cannot be set.
run_idle() {
  if chrt --idle 0 true 2>/dev/null; then chrt --idle 0 "$@"; else nice -n 19 "$@"; fi
}

case "$1" in
  demo)
    # Only what the demo runs: no tests, no benchmarks (half the first build).
    configure_and_build release -DBUILD_TESTING=OFF -DOMNI_BUILD_BENCHMARKS=OFF \
      -- omniteam omniteam-server omniteam-agent omniteam-strategy-host
    # The demo: configs/default_robot.txtpb (6 v 6, basic against formation), one agent
    # process per robot, a motor of blue 2 failing at 40 s — three minutes of play in well
    # under a minute — recorded to build/release/demo.omlog with its viewer demo.html.
    build/release/bin/omniteam match --config configs/default_robot.txtpb --duration-s 180 \
      --fault blue:2:motor1:open@40s --summary-json build/release/demo-summary.json \
      --log build/release/demo.omlog --html
    echo
    echo "Replay it: build/release/bin/omniteam replay build/release/demo.omlog [--at 41s | --robot blue:2 --from 39s --to 45s | --verify]"
    echo "Watch it:  open build/release/demo.html in a browser"
    ;;
  test)
    configure_and_build release -DBUILD_TESTING=ON -DOMNI_BUILD_BENCHMARKS=ON
    # The other builds compile in the background at idle priority (SCHED_IDLE: they take
    # only what the tests leave) while tests run — tests wait on processes and timers and
    # leave much of this 2-core machine idle (alone, the release tests used 0.68 of its 2
    # cores): the ASan build beside the release tests, the fuzz and tsan builds and then the
    # fuzzing beside the ASan tests. Measured from clean clones on this machine: 21.6 minutes
    # (21.4 with the fuzzing after the ASan tests), against 25.6 one step after the other
    # (the tests themselves run slower beside a build, so every test here must hold under
    # load); 17.5 minutes since the builds were trimmed (docs/reliability.md "CI time").
    # Each build's output goes to build/<preset>-build.log, shown if it fails.
    for preset in asan fuzz tsan; do configure "$preset"; done
    background_build() {
      local preset=$1
      if ! run_idle cmake --build --preset "$preset" -j "$jobs" >"build/$preset-build.log" 2>&1; then
        tail -n 60 "build/$preset-build.log" >&2
        echo "build $preset: FAILED (log: build/$preset-build.log)" >&2
        return 1
      fi
      echo "build $preset: done (log: build/$preset-build.log)"
    }
    # Fuzzing (issue #10): each libFuzzer target for a bounded time on its seed corpus, with
    # ASan and UBSan; any crash fails the run and leaves the input in build/fuzz/.
    fuzz_one() {
      local target=$1 work
      work=$(mktemp -d)
      if ! (cd build/fuzz && "bin/${target}_fuzz" -max_total_time="${OMNI_FUZZ_SECONDS:-20}" -rss_limit_mb=2048 \
              -print_final_stats=1 "$work" "../../tests/fuzz/corpus/$target" >"fuzz-$target.log" 2>&1); then
        rm -rf "$work"
        tail -n 40 "build/fuzz/fuzz-$target.log" >&2
        echo "fuzz $target: FAILED (log: build/fuzz/fuzz-$target.log)" >&2
        return 1
      fi
      rm -rf "$work"
      local runs
      runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build/fuzz/fuzz-$target.log" | grep -o '[0-9]*$' || echo "?")
      echo "fuzz $target: $runs executions in ${OMNI_FUZZ_SECONDS:-20} s, no crash"
    }
    # fuzzing: every target, one per core at a time (each is single-threaded), at idle
    # priority (it runs beside the ASan tests' last minutes: what it gets is what they leave).
    fuzzing() {
      local failed=0 pids=() target pid
      for target in agent_datagram server_datagram omlog ssl_log cli_values view_request; do
        run_idle_function fuzz_one "$target" &
        pids+=($!)
        if [ ${#pids[@]} -ge "$jobs" ]; then
          for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
          pids=()
        fi
      done
      for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
      [ "$failed" = 0 ]
    }
    # run_idle_function FUNCTION ARGS…: a shell function at idle priority (chrt on this shell's
    # child, as run_idle does for a command).
    run_idle_function() {
      chrt --idle -p 0 "$BASHPID" 2>/dev/null || renice -n 19 -p "$BASHPID" >/dev/null 2>&1 || true
      "$@"
    }
    # start_steps STEP…: the steps one after the other, in the background — a preset's name
    # builds it, `fuzzing` runs the fuzz targets — in a process group of their own ($! is its
    # leader), so that a failed run stops them and their compilers too (the EXIT trap
    # signals only those groups, each by its leader's pid). A failed step ends the chain.
    groups=()
    trap 'for g in "${groups[@]}"; do [ "$g" -gt 1 ] && kill -- "-$g" 2>/dev/null; done; true' EXIT
    start_steps() {
      setsid bash -c "$(declare -f run_idle background_build fuzz_one fuzzing run_idle_function); jobs=$jobs
        for step in $*; do
          if [ \$step = fuzzing ]; then fuzzing || exit 1; else background_build \$step || exit 1; fi
        done" &
      groups+=("$!")
    }
    # finish_steps: waits for the last steps started; fails if one of them did.
    finish_steps() {
      local leader=${groups[-1]}
      wait "$leader" || return 1
      unset 'groups[-1]'
    }
    start_steps asan
    ctest --preset release -j "$jobs"  # a failure ends the run here, and the EXIT trap the builds
    finish_steps || exit 1
    # The fuzz and tsan builds, then the fuzzing, beside the ASan tests.
    start_steps fuzz tsan fuzzing
    # ASan and UBSan (the Debug build at -O1).
    ctest --preset asan -j "$jobs"
    finish_steps || exit 1
    # ThreadSanitizer: the test programs of the threaded parts only; a race fails the run.
    ctest --preset tsan -j "$jobs"
    ;;
  *) usage ;;
esac
