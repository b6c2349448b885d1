#!/bin/bash
# The share of edge pixels left at the clear colour (max_clear_edge_fraction,
# README "Envelopes"), measured where it can be here: MSAA 4 derived from
# MSAA 1 alone on lavapipe (the real MSAA 4 references left out), then the
# real MSAA 4 pictures of lavapipe and SwiftShader judged with it, plain and
# with a resolve that returns one sample. Prints one line per device, fault
# and fixture. Run from the repository root after `cargo build --release`.
set -euo pipefail
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
B=${B:-target/release/vkgate}
REFS=/tmp/clear-edges-refs
rm -rf "$REFS" && cp -r reference-images "$REFS" && find "$REFS" -name 'msaa-4*' -delete
"$B" envelope --device lavapipe --derive 4 --from 1 --references "$REFS" > /dev/null 2>&1
for dev in lavapipe swiftshader; do
  for inj in none resolve-one-sample; do
    args=(); [ "$inj" != none ] && args=(--inject "$inj")
    icd=(); [ "$dev" = swiftshader ] && icd=(env VK_DRIVER_FILES=/usr/lib/chromium/vk_swiftshader_icd.json)
    out=/tmp/clear-edges-$dev-$inj
    "${icd[@]}" "$B" run --device "$dev" --references "$REFS" msaa-4 --no-validation --reruns 0 \
      --jobs 2 "${args[@]}" --out "$out" --force > /dev/null 2>&1 || true
    python3 - "$out" "$dev $inj" <<'PY'
import json, sys, collections
r = json.load(open(sys.argv[1] + "/results.json"))
per = collections.defaultdict(list)
for c in r["cases"]:
    m = c.get("metrics", {})
    if "envelope_clear_edge_fraction" in m:
        per[c["key"]["fixture"]].append((m["envelope_clear_edge_fraction"], m["envelope_edge_pixels"], c["outcome"]))
for f, v in sorted(per.items()):
    fr = [x[0] for x in v]
    print(f"{sys.argv[2]:30s} {f:8s} clear edges {min(fr):.3f}..{max(fr):.3f} of {int(v[0][1])} edge pixels;"
          f" {len(v)} cases: {dict(collections.Counter(x[2] for x in v))}")
PY
  done
done
