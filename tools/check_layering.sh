#!/usr/bin/env bash
# Holds the include graph to the dependency directions written in docs/architecture.md
# (issue #11): every `#include "…"` in a part's sources must name a header of the part
# itself or of a part it may use. The compiler already refuses a header of a target that
# is not linked (per-target include roots); this check refuses a link in the wrong
# direction too. Tests and benchmarks have rows of their own. The check's own fixture
# (tests/tools/layering_fixture, a tree that breaks its table on purpose) is skipped.
# Usage: tools/check_layering.sh [REPOSITORY_ROOT]. Exit 1 on a violation.
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
doc="$root/docs/architecture.md"
[ -f "$doc" ] || { echo "check_layering: no $doc" >&2; exit 2; }

# The table: the lines between ```layering and ``` — "part: parts it may use".
table=$(awk '/^```layering/{on=1; next} /^```/{on=0} on' "$doc")
[ -n "$table" ] || { echo "check_layering: $doc has no \`\`\`layering block" >&2; exit 2; }

# Every quoted include of the sources, as "path:line:text" relative to the root.
includes=$(cd "$root" && grep -rnE '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' \
             --include='*.cpp' --include='*.hpp' --include='*.cc' --include='*.h' \
             --exclude-dir=build --exclude-dir=.git --exclude-dir=layering_fixture . | sed 's#^\./##' || true)

# One pass: the part a path belongs to is the longest part name that is a prefix of it — a
# folder ("server/match") or a file stem ("tools/child_process"); headers of the plug-in
# ABI ("omniteam/…") are the part strategy/include.
awk -v table="$table" '
  function part_of(path,    best, p) {
    if (path ~ /^omniteam\//) path = "strategy/include/" path
    best = ""
    for (p in allowed) {
      if ((index(path, p "/") == 1 || index(path, p ".") == 1) && length(p) > length(best)) best = p
    }
    return best
  }
  BEGIN {
    n = split(table, lines, "\n")
    for (i = 1; i <= n; ++i) {
      line = lines[i]
      sub(/#.*/, "", line)
      if (line ~ /^[[:space:]]*$/) continue
      part = line; sub(/:.*/, "", part); gsub(/[[:space:]]/, "", part)
      uses = line; sub(/^[^:]*:/, "", uses)
      allowed[part] = " " part " " uses " "
      ++parts
    }
  }
  {
    file = $0; sub(/:.*/, "", file)
    rest = $0; sub(/^[^:]*:/, "", rest)
    number = rest; sub(/:.*/, "", number)
    header = rest; sub(/^[^"]*"/, "", header); sub(/".*/, "", header)
    from = part_of(file)
    if (from == "") next
    to = part_of(header)
    if (to == "") next
    ++checked
    if (index(allowed[from], " " to " ") == 0) {
      printf "%s:%s: includes \"%s\": %s may not use %s (docs/architecture.md)\n", file, number, header, from, to > "/dev/stderr"
      ++violations
    }
  }
  END {
    if (violations > 0) {
      printf "check_layering: %d include(s) against the layering\n", violations > "/dev/stderr"
      exit 1
    }
    printf "check_layering: %d includes across %d parts follow docs/architecture.md\n", checked, parts
  }' <<<"$includes"
