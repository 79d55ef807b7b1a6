# Shared by the CLI test scripts: `source` it after setting nothing; it takes the prolit binary and
# the source tree from $1 and $2, makes a scratch folder removed at exit, and defines
#   check "what" command...   (counts failures in $fails; print "ok" / "FAIL")
prolit=$(readlink -f "$1")
src=$(readlink -f "$2")
tmp=$(mktemp -d)
trap 'chmod -R u+w "$tmp" 2>/dev/null; rm -rf "$tmp"' EXIT
fails=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok   - $what"; else echo "FAIL - $what"; fails=$((fails + 1)); fi
}
