#!/usr/bin/env bash
# Installs what is missing, builds every preset CI covers, and runs all their tests.
#   scripts/test.sh              host + host-asan + cortex-m4 + cortex-m7 (the full suite), then
#                                cortex-m33 + cortex-m55 for the kernels only, then
#                                scripts/test-package.sh (install, examples/, sub-project) (CI runs this)
#   scripts/test.sh host         one preset only
#   scripts/test.sh host cortex-m4 cortex-m4-stm32   adds the STM32F405 board (not in the default
#                                list: its build, target tests and the two host HIL runs it enables
#                                take about 4.5 minutes)
# cortex-m33 / cortex-m55 build only the kernel tests, the benchmark, the tick profile, the link
# test (the M55's vector CRC and COBS) and the firmware image, and run their target tests (a few
# minutes): the rest of the firmware is the same source the M4 and M7 presets test in full.
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi
cd "$(dirname "$0")/.."

scripts/install-deps.sh

presets=("$@")
if ((${#presets[@]} == 0)); then presets=(host host-asan cortex-m4 cortex-m7 cortex-m33 cortex-m55); fi
kernel_only_targets=(quadfx-target-selftest quadfx-target-kernels quadfx-bench-target quadfx-profile quadfx-target-link quadfx-fw)
kernel_only_tests='^target\.(selftest|kernels|bench|profile_stages|link)$'
is_kernel_only() { [[ "$1" == cortex-m33 || "$1" == cortex-m55 ]]; }

# "=== name" at the start of each phase, and the seconds it took at its end (where CI's time goes).
started=${SECONDS}
last_phase=""
phase_start=${SECONDS}
end_phase() {
  if [[ -n "${last_phase}" ]]; then echo "=== ${last_phase}: $((SECONDS - phase_start)) s"; fi
  last_phase=""
}
phase() {
  end_phase
  last_phase="$1"
  phase_start=${SECONDS}
  echo "=== $1"
}
for preset in "${presets[@]}"; do
  phase "${preset}: configure + build"
  cmake --preset "${preset}" >/dev/null
  if is_kernel_only "${preset}"; then
    cmake --build --preset "${preset}" --target "${kernel_only_targets[@]}"
  else
    cmake --build --preset "${preset}"
  fi
done
status=0
for preset in "${presets[@]}"; do
  phase "${preset}: tests"
  if is_kernel_only "${preset}"; then
    ctest --preset "${preset}" -R "${kernel_only_tests}" || status=1
  else
    ctest --preset "${preset}" || status=1
  fi
done
# The package (install + examples/firmware on host and M4, and on the STM32F405 when its preset
# is in the list) and the sub-project checks.
if [[ " ${presets[*]} " == *" host "* && " ${presets[*]} " == *" cortex-m4 "* ]]; then
  stm32=()
  if [[ " ${presets[*]} " == *" cortex-m4-stm32 "* ]]; then stm32=(build/cortex-m4-stm32); fi
  phase "package"
  scripts/test-package.sh build/host build/cortex-m4 "${stm32[@]}" || status=1
fi
end_phase
echo "test.sh: $((SECONDS - started)) s in all, exit ${status}"
exit ${status}
