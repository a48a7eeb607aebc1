#!/usr/bin/env bash
# Installs what is missing, builds every preset CI covers, and runs all their tests.
#   scripts/test.sh              host + host-asan + cortex-m4 + cortex-m7 (the full suite; CI runs this),
#                                then scripts/test-package.sh (install, examples/, sub-project)
#   scripts/test.sh host         one preset only
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh

presets=("$@")
if ((${#presets[@]} == 0)); then presets=(host host-asan cortex-m4 cortex-m7); fi

for preset in "${presets[@]}"; do
  echo "=== ${preset}: configure + build"
  cmake --preset "${preset}" >/dev/null
  cmake --build --preset "${preset}"
done
status=0
for preset in "${presets[@]}"; do
  echo "=== ${preset}: tests"
  ctest --preset "${preset}" || status=1
done
# The package (install + examples/firmware on host and M4) and the sub-project checks.
if [[ " ${presets[*]} " == *" host "* && " ${presets[*]} " == *" cortex-m4 "* ]]; then
  scripts/test-package.sh build/host build/cortex-m4 || status=1
fi
exit ${status}
