#!/bin/bash
# On the lent NVIDIA host: the default suite (envelope compare, the lavapipe
# references and envelopes, MSAA 2 and 8 derived, no overrides) as it is and
# under every picture fault of the catalogue, then `vkgate calibrate`.
# Results under $OUT. Timing-gate calibration: docs/reports/timing-gate/.
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp
B=.gl/bin/vkgate
# .gl/ holds libvulkan1 and the glvnd libraries the NVIDIA ICD needs
# (libglvnd0, libglx0, libegl1, libgl1, libgles2, libopengl0): without them
# vkCreateInstance reports ERROR_INCOMPATIBLE_DRIVER.
{ lscpu | grep -E '^(CPU\(s\)|Thread|Core|Socket|Model name)'; nvidia-smi -L; $B devices; } > "$OUT/host.txt" 2>&1
# KINDS picks the runs (default: plain and every fault); CALIBRATE=0 leaves
# out `vkgate calibrate` (which runs every fault itself): the two halves fit
# the device's 10-minute call limit apart.
ALL="none viewport-shift=1px viewport-shift=0.5px lod-bias=2 nearest v-flip drop-draw
  clear-off=8 block swap-rb drop-secondary resolve-one-sample depth-off depth-reversed
  cull-wrong-face srgb-skip srgb-double material-swap"
for kind in ${KINDS:-$ALL}; do
  inj=(); [ "$kind" != none ] && inj=(--inject "$kind")
  rm -rf "/tmp/cal-$kind"
  $B run --device nvidia --no-validation --reruns 0 "${inj[@]}" --out "/tmp/cal-$kind" > /dev/null 2>&1
  python3 - "$kind" >> "$OUT/faults.txt" <<'PY'
import json, sys, collections
k = sys.argv[1]; r = json.load(open(f"/tmp/cal-{k}/results.json"))
per = collections.defaultdict(lambda: [0, 0]); msgs = collections.Counter()
for c in r["cases"]:
    if c["outcome"] == "skip": continue
    key = (c["key"]["fixture"], c["key"]["msaa"]); per[key][1] += 1
    if c["outcome"] != "pass":
        per[key][0] += 1; msgs[c["message"][:90]] += 1
print(k, " ".join(f"{f}/msaa-{m}:{a}/{b}" for (f, m), (a, b) in sorted(per.items())))
if k in ("none", "resolve-one-sample"):
    for m, n in msgs.most_common(8): print("   ", n, m)
    worst, low = {}, {}
    for c in r["cases"]:
        m = c.get("metrics", {})
        if "envelope_failing_pixels" in m:
            key = (c["key"]["fixture"], c["key"]["msaa"])
            v = (m["envelope_failing_pixels"], m["envelope_shifted_pixels"], m["envelope_max_excess"],
                 -m.get("envelope_intermediate_fraction", -1.0), m.get("envelope_clear_edge_fraction", -1.0))
            worst[key] = tuple(max(a, b) for a, b in zip(worst.get(key, (0, 0, 0, -1.0, -1.0)), v))
            lo = low.get(key, 2.0); low[key] = min(lo, m.get("envelope_clear_edge_fraction", 2.0))
    print("    worst (failing, shifted, excess, -lowest intermediate fraction, highest clear-edge fraction):",
          {f"{f}/msaa-{m}": v for (f, m), v in sorted(worst.items())})
    print("    lowest clear-edge fraction:", {f"{f}/msaa-{m}": round(v, 4) for (f, m), v in sorted(low.items()) if v <= 1})
PY
done
mkdir -p "$OUT/cornell"
[ -d /tmp/cal-none ] && cp /tmp/cal-none/summary.md "$OUT/default-summary.md"
for m in 1 2 4 8; do cp "/tmp/cal-none/pictures/cornell/front/256x256/threads-1/msaa-$m/pass-tiled.png" "$OUT/cornell/msaa-$m.png"; done
[ "${CALIBRATE:-1}" = 0 ] && exit 0
$B calibrate --device nvidia --out /tmp/calib > "$OUT/calibrate.log" 2>&1
cp /tmp/calib/calibration.md "$OUT/calibrate-nvidia.md"; cp /tmp/calib/calibration.json "$OUT/calibration-nvidia.json"
