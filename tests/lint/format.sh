#!/bin/sh
# format.sh check|fix - clang-format (.clang-format) over the project's C sources.
#   check: lists each file clang-format would change and fails if there is one;
#   fix:   rewrites those files in place.
# Generated sources (the cantools output in firmware/proto/, cli/can/can_print_gen.*)
# are left as their generators write them.
set -eu
mode=${1:-check}
CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
files=$(git ls-files -- 'lib/*.[ch]' 'cli/*.[ch]' 'firmware/*.[ch]' 'tests/*.[ch]' \
                        'python/*.[ch]' 'tools/*.[ch]' 'bench/*.[ch]' \
        | grep -v -e '^firmware/proto/' -e '^cli/can/can_print_gen\.' \
                  -e '^firmware/params/sparky_params_default\.h$' || true)
n=0; bad=0
for f in $files; do
  n=$((n + 1))
  case $mode in
  check)
    k=$($CLANG_FORMAT --dry-run "$f" 2>&1 | grep -c 'warning:' || true)
    if [ "$k" -gt 0 ]; then bad=$((bad + 1)); echo "  $f: $k places"; fi ;;
  fix) $CLANG_FORMAT -i "$f" ;;
  *) echo "usage: $0 check|fix" >&2; exit 2 ;;
  esac
done
if [ "$mode" = check ]; then
  echo "clang-format: $n files, $bad would change"
  [ "$bad" -eq 0 ] || { echo "run \`make format\` to apply .clang-format"; exit 1; }
fi
