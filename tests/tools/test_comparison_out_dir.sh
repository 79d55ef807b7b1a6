#!/usr/bin/env bash
# The comparison scripts' output folder rule (tools/calibration/common.sh, cmp_out_dir): they delete
# and rewrite subfolders of OUT, so OUT must be new, empty or their own earlier output. Hostile
# choices (., .., the repository, a parent holding other files, a file, a special file) are refused
# with exit 2 and left exactly as they were; a relative OUT is resolved against the caller's directory.
#   test_comparison_out_dir.sh PROJECT_SOURCE_DIR
set -u
src=$1
. "$src/tools/calibration/common.sh"
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
fails=0
check() { if eval "$2"; then echo "ok   $1"; else echo "FAIL $1"; fails=$((fails + 1)); fi; }
refused() { # refused DIR_ARG: exit 2, nothing created
  local before after
  before=$(cd "$t" && find . | sort | md5sum)
  (cd "$t/work" && cmp_out_dir "$1" /unused .marker >/dev/null 2>&1)
  local rc=$?
  after=$(cd "$t" && find . | sort | md5sum)
  [ "$rc" -eq 2 ] && [ "$before" = "$after" ]
}
mkdir -p "$t/work/sub" "$t/work/empty" && echo keep >"$t/work/user.txt" && echo keep >"$t/work/sub/a.txt"
mkfifo "$t/work/fifo"
ln -s "$t/work/sub" "$t/work/link"
check "refuses . (a folder holding other files)" 'refused .'
check "refuses .. (a parent holding other files)" 'refused ..'
check "refuses sub/.. (a path through ..)" 'refused sub/..'
check "refuses an absolute non-empty folder" "refused '$t/work/sub'"
check "refuses a file" 'refused user.txt'
check "refuses a FIFO" 'refused fifo'
check "refuses /dev/zero" 'refused /dev/zero'
check "refuses a symlink to a non-empty folder" 'refused link'
check "refuses the repository" "refused '$src'"
check "the user's files are unchanged" '[ "$(cat "$t/work/user.txt" "$t/work/sub/a.txt")" = "keep
keep" ]'
got=$(cd "$t/work" && cmp_out_dir new /unused .marker)
check "a relative new folder is created under the caller's directory" '[ "$got" = "$(cd "$t/work" && pwd -P)/new" ] && [ -f "$t/work/new/.marker" ]'
got=$(cd "$t/work" && cmp_out_dir empty /unused .marker)
check "an empty folder is accepted" '[ "$got" = "$(cd "$t/work" && pwd -P)/empty" ]'
echo data >"$t/work/new/result.csv"
got=$(cd "$t/work" && cmp_out_dir new /unused .marker)
check "the script's own earlier output is accepted again" '[ $? -eq 0 ] && [ -f "$t/work/new/result.csv" ]'
check "another script's output is refused" '(cd "$t/work" && ! cmp_out_dir new /unused .other >/dev/null 2>&1) && [ ! -e "$t/work/new/.other" ]'
got=$(cd "$t/work" && cmp_out_dir "" "$t/work/default" .marker)
check "no argument: the default folder" '[ "$got" = "$(cd "$t/work" && pwd -P)/default" ]'
# tools/cross_renderer_set.sh checks its arguments before it makes OUT: a bad one leaves nothing behind.
xr() { (cd "$t/work" && bash "$src/tools/cross_renderer_set.sh" "$@" >/dev/null 2>&1); }
check "cross_renderer_set refuses the repository as OUT" "! xr '$src' && [ ! -e '$src/.cross_renderer_set' ]"
check "cross_renderer_set refuses an unknown scene before making OUT" '! xr xr1 --only nope && [ ! -e "$t/work/xr1" ]'
check "cross_renderer_set refuses scene names with ../ or an absolute path (only the list's names)" \
  '! xr xr1 --only ../00_wine_cup_upright_calm_A && ! xr xr1 --only /etc && [ ! -e "$t/work/xr1" ]'
check "cross_renderer_set refuses --spp 0 and --spp 1e308 before making OUT" '! xr xr2 --spp 0 && ! xr xr2 --spp 1e308 && [ ! -e "$t/work/xr2" ]'
check "cross_renderer_set refuses a model folder without a model before making OUT" '! xr xr3 --eval sub && [ ! -e "$t/work/xr3" ]'
[ "$fails" -eq 0 ] || { echo "$fails check(s) failed"; exit 1; }
echo "all checks passed"
