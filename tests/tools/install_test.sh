#!/usr/bin/env bash
# `cmake --install` of this build into a fresh prefix; the example plug-in built as its own
# project against the installed package (find_package(omniteam), omniteam::strategy_plugin);
# and the installed omniteam, run from outside the build tree, playing a match with it:
# it finds its own server and agents next to itself.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR. Prints "install: OK" when all of it holds.
set -euo pipefail
build=$1
source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
for program in omniteam omniteam-server omniteam-agent omniteam-strategy-host; do
  [ -x "$work/prefix/bin/$program" ] || { echo "install: no $program in $work/prefix/bin" >&2; exit 1; }
done
[ -f "$work/prefix/include/omniteam/strategy_plugin.h" ] || { echo "install: no plug-in header" >&2; exit 1; }
cmake -S "$source/examples/strategy_plugin" -B "$work/plugin" -DCMAKE_PREFIX_PATH="$work/prefix" \
      -DCMAKE_BUILD_TYPE=Release >/dev/null
grep -q "^omniteam_DIR:PATH=$work/prefix/" "$work/plugin/CMakeCache.txt" || {
  echo "install: the plug-in project did not take omniteam from the installed package" >&2
  exit 1
}
cmake --build "$work/plugin" >/dev/null
cd "$work"
"$work/prefix/bin/omniteam" match --robots-per-team 1 --duration-s 4 --blue "$work/plugin/libchaser_strategy.so" \
  --quiet --summary-json "$work/summary.json" >/dev/null
grep -q "\"blue\": \"$work/plugin/libchaser_strategy.so\"" "$work/summary.json" || {
  echo "install: the match did not play the plug-in" >&2
  exit 1
}
echo "install: OK"
