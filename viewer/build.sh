#!/usr/bin/env bash
# Builds the viewer page viewer/dist/viewer.html (three.js bundled in, no network at view
# time) from viewer/index.html and viewer/src/. Installs the pinned npm packages
# (package-lock.json) first when they are missing.
#   viewer/build.sh            rebuild dist/viewer.html
#   viewer/build.sh --check    exit 1 when dist/viewer.html is not what the sources give
#   viewer/build.sh --deps-only   only install the npm packages (scripts/install-deps.sh)
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" ]]; then sed -n '2,/^set -euo/{/^#/p}' "$0"; exit 0; fi
cd "$(dirname "$0")"
# node_modules holds every package of the lock file at its locked version, or npm ci makes it so.
if ! node -e 'const l=require("./package-lock.json");const fs=require("fs");for(const [p,v] of Object.entries(l.packages)){if(!p||v.optional)continue;const m=JSON.parse(fs.readFileSync(p+"/package.json"));if(m.version!==v.version)process.exit(1)}' 2>/dev/null; then
  echo "viewer: npm ci (viewer/package-lock.json)"
  npm ci --no-audit --no-fund --loglevel=error
fi
if [[ "${1:-}" == "--deps-only" ]]; then exit 0; fi
exec node build.mjs "$@"
