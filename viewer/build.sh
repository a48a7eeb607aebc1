#!/usr/bin/env bash
# Builds the viewer page viewer/dist/viewer.html (three.js bundled in, no network at view
# time) from viewer/index.html and viewer/src/. Installs the pinned npm packages
# (package-lock.json) first when they are missing.
#   viewer/build.sh            rebuild dist/viewer.html
#   viewer/build.sh --check    exit 1 when dist/viewer.html is not what the sources give
set -euo pipefail
cd "$(dirname "$0")"
if ! node -e 'const l=require("./package-lock.json");const fs=require("fs");for(const [p,v] of Object.entries(l.packages)){if(!p||v.optional)continue;const m=JSON.parse(fs.readFileSync(p+"/package.json"));if(m.version!==v.version)process.exit(1)}' 2>/dev/null; then
  npm ci --no-audit --no-fund --loglevel=error
fi
exec node build.mjs "$@"
