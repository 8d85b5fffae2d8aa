#!/usr/bin/env bash
# The longest functions of the program and its libraries (tests left out), from universal-ctags' start and
# end lines: "lines  function  file:line", longest first.
#   scripts/long-functions.sh [N]      the N longest (default 10)
#   scripts/long-functions.sh --check  what CI runs: fails when docs/architecture.md's list (between its
#       "longest functions" markers) is not the script's, or when a function over 100 lines has no
#       "(long: why)" in the comment above it
set -euo pipefail
cd "$(dirname "$0")/.."
LIMIT=100
DIRS=(app calib common dynamics fem materials mesh)

list() {
  ctags -x --languages=C++ --kinds-c++=f --fields=+ne --_xformat="%{end} %n %N %F" -R "${DIRS[@]}" |
    awk '$3 !~ /^__anon/ { printf "%d %s %s:%d\n", $1 - $2 + 1, $3, $4, $2 }' |
    sort -k1,1nr -k3,3 -k2,2
}

table() {  # the markdown table of the N longest (files without line numbers: an edit above a function moves it)
  echo "| lines | function | file |"
  echo "|---:|---|---|"
  list | awk -v n="$1" 'NR <= n' | awk '{ sub(/:[0-9]+$/, "", $3); printf "| %d | `%s` | `%s` |\n", $1, $2, $3 }'
}

if [ "${1:-}" != "--check" ]; then
  list | awk -v n="${1:-10}" 'NR <= n' | awk '{ printf "%5d  %-28s %s\n", $1, $2, $3 }'
  exit 0
fi

status=0
doc=docs/architecture.md
want=$(table 10)
have=$(sed -n '/<!-- longest functions: begin -->/,/<!-- longest functions: end -->/p' "$doc" | sed '1d;$d')
if [ "$want" != "$have" ]; then
  echo "long-functions: $doc's list of the longest functions is stale; the current one:" >&2
  echo "$want" >&2
  status=1
fi
# A function over the limit says why in the comment block right above its definition.
while read -r lines name where; do
  [ "$lines" -gt "$LIMIT" ] || continue
  file=${where%:*}
  line=${where##*:}
  start=$line
  while [ "$start" -gt 1 ]; do
    prev=$(sed -n "$((start - 1))p" "$file")
    [[ $prev =~ ^[[:space:]]*// ]] || [[ $prev =~ ^[[:space:]]*(template|static|inline|\[\[) ]] || break
    start=$((start - 1))
  done
  if ! sed -n "${start},${line}p" "$file" | grep -q "(long: "; then
    echo "long-functions: $name ($where) has $lines lines (limit $LIMIT) and no \"(long: why)\" in its comment" >&2
    status=1
  fi
done < <(list)
exit $status
