#!/bin/bash
# On the lent NVIDIA host (issue #28, the house in layers): the renderer's
# fault list, submission kinds, timestamp table and SampleCount, and the
# harness's layers, on a real GPU. The
# default suite under the validation layers and the faults suite (crash,
# hang, flake, device loss, wrong picture), each case's outcome and verdict
# printed for comparison with the previous binary's; then `report` of the
# default run against three copies of itself (one verdict: exit 0, passed
# everywhere). Results in $OUT/results.tar.gz.
set -uo pipefail
BUDGET_S=${BUDGET_S:-400}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
mkdir -p /tmp/vvl && dpkg -x .gl/vl/vulkan-validationlayers_*.deb /tmp/vvl
VVL=(env VK_ADD_LAYER_PATH=/tmp/vvl/usr/share/vulkan/explicit_layer.d LD_LIBRARY_PATH=/tmp/vvl/usr/lib/x86_64-linux-gnu)
step default 200 "${VVL[@]}" $B run --device nvidia --reruns 0 --out /tmp/default
step faults 120 $B run fixtures/faults.toml --device nvidia --out /tmp/faults
for b in b1 b2 b3; do mkdir -p /tmp/$b && cp /tmp/default/results.json /tmp/$b/; done
step report-self 60 $B report /tmp/default /tmp/b1 /tmp/b2 /tmp/b3
# A single-shot command on a lost device: exit 6, saying it was the device.
step render-lost 60 $B render --suite fixtures/faults.toml --device nvidia \
  fault/device-lost/front/128x128/threads-1/msaa-1/pass-tiled --out /tmp/lost.png
for r in default faults; do
  python3 - "$r" > "$R/$r-outcomes.txt" 2>&1 <<'PY'
import json, sys, collections
r = json.load(open(f"/tmp/{sys.argv[1]}/results.json"))
print(r["header"]["device"]["name"], r["header"]["device"]["driver_version"], json.dumps(r["header"]["validation"]))
print(collections.Counter((c["outcome"], c["verdict"]) for c in r["cases"]))
for c in r["cases"]:
    if c["verdict"] not in ("pass", "skip") or sys.argv[1] == "faults":
        print(c["name"], c["outcome"], c["verdict"], c.get("attempts"), c["message"][:120])
PY
done
head -1 /tmp/default/summary.md > "$R/default-title-after-report.txt"
grep -c '<failure' /tmp/default/junit.xml >> "$R/default-title-after-report.txt"
# #29: the report-level timing gate on this GPU (A/A and slow-gpu=50%).
step timing-gate 240 env VKGATE=$B RUN_ARGS="--device nvidia" bash docs/reports/timing-gate/aa.sh /tmp/tg
cp /tmp/tg/counts.txt "$R/timing-gate-counts.txt" 2>/dev/null
tar -czf "$OUT/results.tar.gz" -C /tmp results
cat "$R/steps.txt" "$R/default-outcomes.txt" "$R/faults-outcomes.txt" "$R/default-title-after-report.txt" "$R/timing-gate.log"
