#!/usr/bin/env bash
# Holds the include graph to the dependency directions written in docs/architecture.md
# (issue #11): every `#include "…"` in a part's sources must name a header of the part
# itself or of a part it may use. The compiler already refuses a header of a target that
# is not linked (per-target include roots); this check refuses a link in the wrong
# direction too. Usage: tools/check_layering.sh [REPOSITORY_ROOT]. Exit 1 on a violation.
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
doc="$root/docs/architecture.md"
[ -f "$doc" ] || { echo "check_layering: no $doc" >&2; exit 2; }

# The table: the lines between ```layering and ``` — "part: parts it may use".
table=$(awk '/^```layering/{on=1; next} /^```/{on=0} on' "$doc")
[ -n "$table" ] || { echo "check_layering: $doc has no \`\`\`layering block" >&2; exit 2; }

declare -A allowed
parts=()
while IFS= read -r line; do
  line=${line%%#*}
  [[ "$line" =~ ^[[:space:]]*$ ]] && continue
  part=${line%%:*}
  part=${part//[[:space:]]/}
  allowed[$part]=" $part ${line#*:} "
  parts+=("$part")
done <<<"$table"

# The part a path belongs to: the longest part name that is a prefix of it — a folder
# ("server/match") or a file stem ("tools/child_process"). Headers of the plug-in ABI
# ("omniteam/…") are the part strategy/include.
part_of() {
  local path=$1 best=""
  [[ "$path" == omniteam/* ]] && path="strategy/include/$path"
  for p in "${parts[@]}"; do
    if [[ ( "$path" == "$p"/* || "$path" == "$p".* ) && ${#p} -gt ${#best} ]]; then best=$p; fi
  done
  echo "$best"
}

violations=0
checked=0
while IFS= read -r file; do
  rel=${file#"$root"/}
  from=$(part_of "$rel")
  [ -n "$from" ] || continue
  while IFS= read -r hit; do
    number=${hit%%:*}
    header=$(sed -E 's/^[^"]*"([^"]+)".*$/\1/' <<<"${hit#*:}")
    to=$(part_of "$header")
    [ -n "$to" ] || continue
    checked=$((checked + 1))
    if [[ "${allowed[$from]}" != *" $to "* ]]; then
      echo "$rel:$number: includes \"$header\": $from may not use $to (docs/architecture.md)" >&2
      violations=$((violations + 1))
    fi
  done < <(grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]+"' "$file" || true)
done < <(find "$root" -path "$root/build" -prune -o -path "$root/.git" -prune -o -type f \
           \( -name '*.cpp' -o -name '*.hpp' -o -name '*.cc' -o -name '*.h' \) -print | sort)

if [ "$violations" -gt 0 ]; then
  echo "check_layering: $violations include(s) against the layering" >&2
  exit 1
fi
echo "check_layering: $checked includes across ${#parts[@]} parts follow docs/architecture.md"
