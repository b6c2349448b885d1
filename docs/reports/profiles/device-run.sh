#!/bin/bash
# On the lent NVIDIA host: the default suite under every profile of
# ci/profiles (box and Cornell box fixtures, validation off: the host has no
# layers), one line per profile with its counts and skip reasons. $OUT/profiles.txt.
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp
B=.gl/bin/vkgate
for p in ci/profiles/*.json; do
  name=()
  case "$p" in *LUNARG*) name=(--profile-name VP_LUNARG_desktop_baseline_2024) ;; esac
  out="/tmp/prof-$(basename "$p" .json)"
  rm -rf "$out"
  $B run box/ cornell/ --device nvidia --no-validation --profile "$p" "${name[@]}" --out "$out" > "$out.log" 2>&1
  echo "== $p exit $?: $(grep -E '^vkgate: [0-9]+ cases' "$out.log")"
  grep -E '^vkgate:   ' "$out.log"
  python3 - "$out" <<'PY'
import json, sys, collections
r = json.load(open(sys.argv[1] + "/results.json"))
c = collections.Counter(x["message"] for x in r["cases"] if x["outcome"] == "skip")
for m, n in sorted(c.items()): print(f"   {n:4} skip: {m}")
bad = [x for x in r["cases"] if x["verdict"] not in ("pass", "skip", "expected-fail")]
for x in bad[:5]: print("   FAIL", x["name"], x["message"][:120])
PY
done > "$OUT/profiles.txt" 2>&1
$B devices --profile ci/profiles/VP_ANDROID_baseline_2022.json > "$OUT/devices-android.txt" 2>&1
