#!/usr/bin/env bash
# The default suite under every profile of ci/profiles/, on the device
# given (default: the default device), validation on: each run must exit 0
# (everything passes or is skipped with the side that lacks it named), and
# its skip reasons are printed per profile. Exits 1 if any run did not.
#
#   ci/check-profiles.sh                 the default device (lavapipe here)
#   VK_DRIVER_FILES=/usr/lib/chromium/vk_swiftshader_icd.json ci/check-profiles.sh
set -uo pipefail
cd "$(dirname "$0")/.."
source ci/vkgate-bin.sh
root="$(mktemp -d)"
status=0
for p in ci/profiles/*.json; do
    name=()
    case "$p" in *LUNARG*) name=(--profile-name VP_LUNARG_desktop_baseline_2024) ;; esac
    out="$root/$(basename "$p" .json)"
    if "$VKGATE" run --jobs 2 --profile "$p" "${name[@]}" --out "$out" >"$out.log" 2>&1; then
        echo "ok   $(basename "$p"): $(grep -E '^vkgate: [0-9]+ cases in' "$out.log" | sed 's/^vkgate: //')"
    else
        status=1
        echo "FAIL $(basename "$p"): exit $?, see $out.log"
        tail -5 "$out.log"
    fi
done
exit $status
