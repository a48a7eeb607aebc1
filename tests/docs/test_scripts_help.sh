#!/usr/bin/env bash
# Every script a user runs (scripts/, host_sim/, viewer/) answers --help with its header comment
# and exit 0, without doing its job: the output is comment lines only (a script that built,
# installed or trained instead would print its logs).
# usage: test_scripts_help.sh SOURCE_DIR
set -uo pipefail
src=$1
fail=0 n=0
while IFS= read -r s; do
  n=$((n + 1))
  out=$(timeout 20 bash "$s" --help 2>&1)
  rc=$?
  rel=${s#"$src"/}
  if ((rc != 0)); then
    echo "FAIL: $rel --help: exit status $rc"; fail=1; continue
  fi
  if (($(printf '%s\n' "$out" | wc -l) < 2)) || printf '%s\n' "$out" | grep -qv '^#'; then
    echo "FAIL: $rel --help did not print its header comment alone:"; printf '%s\n' "$out" | head -5; fail=1
  fi
done < <(find "$src/scripts" "$src/host_sim" "$src/viewer" -name '*.sh' -not -path '*/node_modules/*' | sort)
((n > 0)) || { echo "FAIL: no script found under $src"; exit 1; }
((fail == 0)) && echo "test_scripts_help: $n scripts answer --help with their header"
exit $fail
