#!/usr/bin/env bash
# The report's CI version: regenerate.sh --ci --fresh writes every table and figure; the
# derived decision tables are valid codegen input.
# usage: test_report_ci.sh REGENERATE_SH BIN_DIR OUT
set -euo pipefail
regen=$1 bin=$2 out=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
rm -rf "$out"
bash "$regen" --ci --fresh "$bin" "$out"
md=$out/README.md
for want in "Claim 1" "Claim 2" "Table 5" "Table 6" "Table 7" "Physically low friction" "Figure 7" "Figure 8" \
            "not trained yet" '(`average`)' '(`multiply`)'; do
  grep -qF -- "$want" "$md" || fail "README.md lacks '$want'"
done
for png in fig5_contact_sequences fig6_low_friction_average fig6_low_friction_multiply fig7_grid_average \
           fig7_grid_multiply fig8_friction_average fig8_friction_multiply; do
  [[ -s $out/$png.png ]] || fail "no $png.png"
done
for mode in average multiply; do
  python3 -c "import json,sys; t=json.load(open(sys.argv[1])); assert len(t['com_height_offset_m'])==len(t['friction_axis'])" \
    "$out/decision_table_$mode.json" || fail "decision_table_$mode.json is malformed"
done
[[ -s $out/rows.jsonl.gz ]] || fail "no rows.jsonl.gz"
echo "report (CI grid): every table and figure written"
