#!/usr/bin/env bash
# Runs the fault-injection suite (fixtures/faults.toml) and checks that the
# runner classified every fault and still ran everything else:
#
#   box/...               outcome pass
#   fault/crash/...       outcome crash    (the worker aborts)
#   fault/hang/...        outcome timeout  (the worker never answers)
#   fault/flaky/...       verdict flake    (fails once, passes on rerun)
#   fault/device-lost/... outcome crash    (VK_ERROR_DEVICE_LOST)
#   fault/wrong-image/... outcome fail     (perturbed picture)
#
# and that `vkgate run` exited 0 or 1 (1 is what the unlisted faults give),
# never 2 or a signal. Extra arguments go to `vkgate run` (e.g. --device).
# Checks results.json with jq, or python3 where jq is missing.
#
#   VKGATE=target/debug/vkgate ci/check-faults.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source ci/vkgate-bin.sh

out="${VKGATE_OUT:-results/faults}"
status=0
"$VKGATE" run fixtures/faults.toml --out "$out" "$@" || status=$?
if [[ $status -ne 0 && $status -ne 1 ]]; then
    echo "check-faults: vkgate run exited $status (expected 0 or 1)" >&2
    exit 1
fi

results="$out/results.json"
expected_cases=$("$VKGATE" list fixtures/faults.toml | wc -l)

if command -v jq >/dev/null 2>&1; then
    problems=$(jq -r --argjson n "$expected_cases" '
      def want:
        if   startswith("box/")               then ["outcome", "pass"]
        elif startswith("fault/crash/")       then ["outcome", "crash"]
        elif startswith("fault/hang/")        then ["outcome", "timeout"]
        elif startswith("fault/flaky/")       then ["verdict", "flake"]
        elif startswith("fault/device-lost/") then ["outcome", "crash"]
        elif startswith("fault/wrong-image/") then ["outcome", "fail"]
        else ["unknown", ""] end;
      (if (.cases | length) != $n then "expected \($n) cases, results.json has \(.cases | length)" else empty end),
      (if .partial then "the run is marked partial" else empty end),
      (.cases[] | (.name | want) as $w
        | if $w[0] == "unknown" then "\(.name): not a case this script knows"
          elif .[$w[0]] != $w[1] then "\(.name): \($w[0]) \(.[$w[0]]), expected \($w[1]) (\(.message))"
          else empty end)
    ' "$results")
else
    problems=$(python3 - "$results" "$expected_cases" <<'PY'
import json, sys
run = json.load(open(sys.argv[1]))
n = int(sys.argv[2])
want = [("box/", "outcome", "pass"), ("fault/crash/", "outcome", "crash"),
        ("fault/hang/", "outcome", "timeout"), ("fault/flaky/", "verdict", "flake"),
        ("fault/device-lost/", "outcome", "crash"), ("fault/wrong-image/", "outcome", "fail")]
if len(run["cases"]) != n:
    print(f"expected {n} cases, results.json has {len(run['cases'])}")
if run.get("partial"):
    print("the run is marked partial")
for c in run["cases"]:
    w = next((w for w in want if c["name"].startswith(w[0])), None)
    if w is None:
        print(f"{c['name']}: not a case this script knows")
    elif c[w[1]] != w[2]:
        print(f"{c['name']}: {w[1]} {c[w[1]]}, expected {w[2]} ({c.get('message', '')})")
PY
)
fi

if [[ -n "$problems" ]]; then
    echo "check-faults: misclassified:" >&2
    echo "$problems" >&2
    exit 1
fi
echo "check-faults: all $expected_cases cases classified as expected (vkgate exit status $status); results in $out"
