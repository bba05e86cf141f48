#!/bin/sh
# The sensitivity runs reported in docs/results.md, resumable: rerun this script and every
# finished value is skipped (its episodes are in runs/sensitivity/values/*/results.csv).
# Each step adds one value to one parameter, then copies that parameter's results.csv,
# tables.md and sensitivity.png to docs/sensitivity/<name>/ and commits them.
# Usage: benchmarks/run_sensitivity.sh [PYTHONPATH of a frozen copy of the code]
set -u
cd "$(dirname "$0")/.."
ROOT=runs/sensitivity
PY=.venv/bin/python
SNAP=${1:-}
COMMON="--runs 20 --iterations 1000 --workers 2 --no-progress"

step() {  # name key values spreads
    name=$1; key=$2; values=$3; spreads=$4
    echo "$(date -u +%H:%M:%S) start $key=$values ($spreads)"
    PYTHONPATH=$SNAP $PY -m gcs_bridge experiment sensitivity --param "$key" --values "$values" \
        --spreads "$spreads" $COMMON --out "$ROOT/$name" || return 1
    mkdir -p "docs/sensitivity/$name"
    cp "$ROOT/$name/results.csv" "$ROOT/$name/tables.md" "$ROOT/$name/sensitivity.png" \
        "docs/sensitivity/$name/"
    for i in 1 2 3 4 5; do
        git add "docs/sensitivity/$name" && \
        git commit -q -m "Sensitivity results: $key = $values ($spreads, 20 runs)" \
            -- "docs/sensitivity/$name" && break
        sleep 5
    done
    echo "$(date -u +%H:%M:%S) done $key=$values"
}

# Priority order on a shared 2-core machine (about 7 episodes a minute): the default, then
# the weaker-drop direction of each constant (the question is whether the findings survive
# less decisive drops than ours), then more values if time allows.
step gamma_full suppression.gamma_full 20 moderate,rapid
step gamma_full suppression.gamma_full 20,4 moderate,rapid
step moderate_p0 spread.moderate.p0 0.07,0.055 moderate
step gamma_full suppression.gamma_full 20,4,10 moderate,rapid
step p_partial suppression.p_partial 0.3,0.6 moderate,rapid
step gamma_partial suppression.gamma_partial 6,2 moderate,rapid
step p_partial suppression.p_partial 0.3,0.6,0.1 moderate,rapid
step gamma_partial suppression.gamma_partial 6,2,12 moderate,rapid
step gamma_full suppression.gamma_full 20,4,10,14 moderate,rapid
echo "$(date -u +%H:%M:%S) all done"
