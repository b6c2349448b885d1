#!/bin/bash
# On the lent NVIDIA host, in one call (issue #27): the envelope checks
# that every load now makes (digests, containment, width) must raise no
# false alarm on a real GPU judged against lavapipe's envelopes.
# 1. `vkgate envelope --check` (no device): every committed envelope.
# 2. The default suite under Debian's validation layers (unpacked from
#    .gl/vl/ into /tmp/vvl).
# 3. The bench suites (fixtures/bench.toml, fixtures/bench-large.toml).
# 4. `vkgate calibrate` (every picture fault and held-out legal variation).
# 5. The attack of #27 on a copy of the references: all-0/all-255 bounds
#    of box msaa-1 with a rewritten sidecar, `--inject drop-draw`: must
#    fail naming the width check.
# Results in $OUT/results.tar.gz and $OUT/steps.txt.
set -uo pipefail
BUDGET_S=${BUDGET_S:-560}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
mkdir -p /tmp/vvl && dpkg -x .gl/vl/vulkan-validationlayers_*.deb /tmp/vvl
VVL=(env VK_ADD_LAYER_PATH=/tmp/vvl/usr/share/vulkan/explicit_layer.d LD_LIBRARY_PATH=/tmp/vvl/usr/lib/x86_64-linux-gnu)

step envelope-check 30 $B envelope --check
step default 200 "${VVL[@]}" $B run --device nvidia --reruns 0 --out /tmp/default
cp /tmp/default/summary.md "$R/default-summary.md" 2>/dev/null
python3 - > "$R/default-outcomes.txt" 2>&1 <<'PY'
import json, collections
r = json.load(open("/tmp/default/results.json"))
print(json.dumps(r["header"]["validation"]), r["header"]["device"]["name"], r["header"]["device"]["driver_version"])
print(collections.Counter((c["outcome"], c["verdict"]) for c in r["cases"]))
for c in r["cases"]:
    if c["verdict"] not in ("pass", "skip"):
        print(c["name"], c["outcome"], c["verdict"], c["message"][:200])
PY
step bench 90 $B bench --device nvidia --repeat 5 --out /tmp/bench
cp /tmp/bench/table2.md "$R/bench-table2.md" 2>/dev/null
step bench-large 90 $B bench fixtures/bench-large.toml --device nvidia --repeat 5 --no-interleaved --out /tmp/bench-large
cp /tmp/bench-large/table2.md "$R/bench-large-table2.md" 2>/dev/null
step calibrate 200 $B calibrate --device nvidia --out /tmp/calib
cp /tmp/calib/calibration.md "$R/calibration-nvidia.md" 2>/dev/null

rm -rf /tmp/refs && cp -r reference-images /tmp/refs
python3 - <<'PY'
import json, zlib, struct
d = "/tmp/refs/box/front/256x256/"
def png(path, value):
    raw = b"".join(b"\0" + bytes([value]) * (256 * 4) for _ in range(256))
    chunk = lambda t, data: struct.pack(">I", len(data)) + t + data + struct.pack(">I", zlib.crc32(t + data))
    open(path, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 256, 256, 8, 6, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
png(d + "msaa-1.lo.png", 0); png(d + "msaa-1.hi.png", 255)
PY
# The sidecar's digests rewritten to match, as the attack would: each
# check names the first file whose digest differs, with its digest.
for i in 1 2 3; do
  $B envelope --check --references /tmp/refs > "$R/attack-check-$i.txt" 2>&1
  python3 - "$R/attack-check-$i.txt" <<'PY'
import json, re, sys
d = "/tmp/refs/box/front/256x256/"
found = re.search(r"msaa-1\.(lo|hi)\.png: its pixels are not those .*? \(digest (b3-[0-9a-f]+-256x256)", open(sys.argv[1]).read())
if found:
    m = json.load(open(d + "msaa-1.envelope.json"))
    m[found.group(1) + "_digest"] = found.group(2)
    json.dump(m, open(d + "msaa-1.envelope.json", "w"))
PY
done
step attack 30 $B run box/front/256x256/threads-1/msaa-1/pass-tiled --exact --device nvidia --no-validation --inject drop-draw --references /tmp/refs --out /tmp/attack
cp /tmp/attack/summary.md "$R/attack-summary.md" 2>/dev/null
tar -czf "$OUT/results.tar.gz" -C /tmp results
cp "$R/steps.txt" "$OUT/steps.txt"
cat "$R/steps.txt"; cat "$R/default-outcomes.txt"
