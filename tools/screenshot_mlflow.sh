#!/usr/bin/env bash
# Screenshot the MLflow UI on a fresh store with a few smoke runs: checks in a real browser
# that a figure's experiment opens on its runs table (runs named <arm>-seed<k>).
#
#   tools/screenshot_mlflow.sh [DIR]        (default DIR=/tmp/ui; PORT=5077 to change)
#
# Needs headless Chromium (Debian: apt-get install -y chromium; CHROMIUM=... for another
# binary) and the project's .venv (make setup). Everything it writes goes to DIR; it
# deletes DIR/mlflow.db, DIR/mlartifacts, DIR/hydra and DIR/report first.
# Writes:
#   DIR/exp-default.png  #/experiments/<id> in a fresh browser profile: what a first visit shows
#   DIR/exp.png          #/experiments/<id>/runs?workflowType=machine_learning: the runs table
#                        (the three job runs and the report run)
#   DIR/exp-jobs.png     the same with the search box set to  tags.sbrl.kind = 'job'
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="${1:-/tmp/ui}"
PORT="${PORT:-5077}"
CHROMIUM="${CHROMIUM:-chromium}"
PY="$REPO/.venv/bin/python"
command -v "$CHROMIUM" >/dev/null || { echo "no $CHROMIUM: apt-get install -y chromium" >&2; exit 2; }
[ -x "$PY" ] || { echo "no $PY: run make setup" >&2; exit 2; }

mkdir -p "$DIR"
rm -rf "$DIR/mlflow.db" "$DIR/mlflow.db.init-lock" "$DIR/mlartifacts" "$DIR/hydra" "$DIR/report"
export MLFLOW_TRACKING_URI="sqlite:///$DIR/mlflow.db"

# 1. a few smoke runs (fig-3.1's three arms, seed 0) and their report run
"$PY" -m sbrl -m experiment=fig_3_1 profile=smoke seed=0 "hydra.sweep.dir=$DIR/hydra"
"$PY" -m sbrl.report fig-3.1 --profile smoke --out "$DIR/report"

# 2. the UI, as `make mlflow-ui` starts it, in its own process group (stopped on exit)
setsid "$REPO/.venv/bin/mlflow" ui --backend-store-uri "$MLFLOW_TRACKING_URI" \
    --host 127.0.0.1 --port "$PORT" >"$DIR/mlflow-ui.log" 2>&1 &
UI_PID=$!
trap 'kill -TERM -- -"$UI_PID" 2>/dev/null || true; wait "$UI_PID" 2>/dev/null || true' EXIT
for _ in $(seq 120); do
    curl -sf "http://127.0.0.1:$PORT/health" >/dev/null && break
    kill -0 "$UI_PID" 2>/dev/null || { cat "$DIR/mlflow-ui.log" >&2; exit 1; }
    sleep 0.5
done
curl -sf "http://127.0.0.1:$PORT/health" >/dev/null || { echo "mlflow ui did not answer" >&2; exit 1; }
EXP_ID="$(curl -sf "http://127.0.0.1:$PORT/api/2.0/mlflow/experiments/get-by-name?experiment_name=fig-3.1" \
          | "$PY" -c 'import json, sys; e = json.load(sys.stdin)["experiment"]; print(e["experiment_id"])')"
echo "experiment fig-3.1: id $EXP_ID"
curl -sf "http://127.0.0.1:$PORT/api/2.0/mlflow/experiments/get?experiment_id=$EXP_ID" \
    | "$PY" -c 'import json, sys; t = {x["key"]: x["value"] for x in json.load(sys.stdin)["experiment"]["tags"]}; print("mlflow.experimentKind =", t.get("mlflow.experimentKind"))'

# 3. screenshots, each in a fresh browser profile (no remembered GenAI / Model training switch)
shot() {  # shot FILE URL
    local profile
    profile="$(mktemp -d)"
    "$CHROMIUM" --headless --disable-gpu --no-sandbox --user-data-dir="$profile" \
        --screenshot="$1" --window-size=1400,900 --virtual-time-budget=15000 "$2" 2>/dev/null
    rm -rf "$profile"
    echo "$1  <-  $2"
}
BASE="http://127.0.0.1:$PORT/#/experiments/$EXP_ID"
JOBS="$("$PY" -c 'import urllib.parse; print(urllib.parse.quote("tags.sbrl.kind = '"'"'job'"'"'"))')"
shot "$DIR/exp-default.png" "$BASE"
shot "$DIR/exp.png" "$BASE/runs?workflowType=machine_learning"
shot "$DIR/exp-jobs.png" "$BASE/runs?workflowType=machine_learning&searchFilter=$JOBS"
