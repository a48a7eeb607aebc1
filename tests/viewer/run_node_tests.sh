#!/bin/sh
# Runs node's test runner on the viewer's tests. Exit 77 (CTest: skipped) only when node, or
# for the browser test (first argument "browser") Debian's chromium, is not installed.
#   run_node_tests.sh unit|browser TEST.mjs...
kind=$1
shift
if ! command -v node >/dev/null 2>&1; then
  echo "node is not installed: skipped (scripts/install-deps.sh installs it)"
  exit 77
fi
if [ "$kind" = browser ]; then
  if [ ! -x "${CHROMIUM:-/usr/bin/chromium}" ]; then
    echo "${CHROMIUM:-/usr/bin/chromium} is not installed: skipped (scripts/install-deps.sh installs Debian's chromium)"
    exit 77
  fi
  here=$(dirname "$0")
  if [ ! -f "$here/../../viewer/node_modules/playwright-core/package.json" ]; then
    echo "viewer/node_modules/playwright-core is missing: run scripts/install-deps.sh (npm ci in viewer/)"
    exit 1
  fi
fi
exec node --test --test-reporter=spec "$@"
