#!/usr/bin/env bash
# check_references.py on a planted tree: every kind of dangling reference and a summary figure
# its README does not state are reported, output locations (build/, out/), placeholders and a
# figure stated in both places are not, and the exit status is 1.
# usage: test_check_references.sh PYTHON CHECKER WORKDIR
set -euo pipefail
py=$1 checker=$2 work=$3
rm -rf "$work" && mkdir -p "$work/kernels/include" "$work/firmware/src" "$work/weights/contact/tanh"
cd "$work"
touch kernels/include/dense.hpp weights/contact/tanh/policy.safetensors
cat > kernels/README.md <<'MD'
# kernels
`kernels/include/dense.hpp` exists, `kernels/include/gone.hpp` does not; see DESIGN.md.
Runs write `out/demo/summary.json` and `build/host/bin/quadfx-sim`; folders
`weights/contact/<schedule>/seed<N>/`, `OUT/README.md`; [here](include/dense.hpp), [gone](../docs/nowhere.md).
MD
cat >> kernels/README.md <<'MD'
| stage | instructions |
|---|---|
| observation | 7,456 |
MD
cat > README.md <<'MD'
| what | figure | measured by |
|---|---|---|
| observation stage | 7,529 instructions, 0.916 / MAC | `kernels/README.md` |
| dense | 7,456 | `kernels/README.md` |
MD
cat > firmware/src/main.cpp <<'CPP'
// The loop (firmware/src/loop.cpp) and dense.hpp.
const char* s = "firmware/not_a_comment.cpp";  // but this comment cites weights/contact/tanh/
#error "the networks are missing: run scripts/regenerate.sh"
CPP
set +e
"$py" "$checker" . > out.txt
rc=$?
set -e
cat out.txt
[[ $rc -eq 1 ]] || { echo "FAIL: exit status $rc, expected 1"; exit 1; }
expected='dangling reference: firmware/src/main.cpp:1: firmware/src/loop.cpp
dangling reference: firmware/src/main.cpp:3: scripts/regenerate.sh
dangling reference: kernels/README.md:2: DESIGN.md
dangling reference: kernels/README.md:2: kernels/include/gone.hpp
dangling reference: kernels/README.md:4: link ../docs/nowhere.md
figure: README.md:3: figure 0.916 is not in kernels/README.md
figure: README.md:3: figure 7,529 is not in kernels/README.md'
got=$(sort out.txt)
if [[ "$got" != "$expected" ]]; then
  echo "FAIL: expected exactly"; echo "$expected"; exit 1
fi
echo "check_references: the planted dangling references and figures, and only they, are reported"
