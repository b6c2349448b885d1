#!/usr/bin/env bash
# Runs `vkgate run` with the given arguments, appends the run's summary.md to
# $GITHUB_STEP_SUMMARY when that is set, and exits with vkgate's status
# (0 passed / matched expectations, 1 regressed, 2 usage or input error).
#
#   ci/run-suite.sh                                  default suite, default device
#   ci/run-suite.sh fixtures/bench.toml --no-validation --repeat 5
#   VKGATE=target/debug/vkgate ci/run-suite.sh --device lavapipe --out results/x
#
# Results go to the folder given with --out, else to $VKGATE_OUT, else to
# results/ci; the script prints it as its last line (`results: DIR`) and, on
# GitHub Actions, sets the step output `dir`.
set -euo pipefail
cd "$(dirname "$0")/.."
source ci/vkgate-bin.sh

out=""
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
    case "${args[i]}" in
        --out) out="${args[i + 1]:-}" ;;
        --out=*) out="${args[i]#--out=}" ;;
    esac
done
if [[ -z "$out" ]]; then
    out="${VKGATE_OUT:-results/ci}"
    args+=(--out "$out")
fi

status=0
"$VKGATE" run "${args[@]}" || status=$?

if [[ -n "${GITHUB_STEP_SUMMARY:-}" ]]; then
    if [[ -f "$out/summary.md" ]]; then
        cat "$out/summary.md" >>"$GITHUB_STEP_SUMMARY"
    else
        echo "vkgate run exited $status without writing $out/summary.md" >>"$GITHUB_STEP_SUMMARY"
    fi
fi
if [[ -n "${GITHUB_OUTPUT:-}" ]]; then
    echo "dir=$out" >>"$GITHUB_OUTPUT"
fi
echo "results: $out (vkgate exit status $status)"
exit "$status"
