# A real GPU on a self-hosted runner labelled `gpu` (NVIDIA by default).
# NOT RUN: there is no GPU runner where this was written.
#
# The runner must have the GPU's Vulkan driver, the Vulkan loader, the
# Khronos validation layers, jq and Rust installed; `vkgate devices` in the
# first step shows what it found. Only pushes to main and manual dispatches
# run here: never run pull requests from forks on a self-hosted runner.
#
# Expectations: ci/expectations/<driver>/ (e.g. ci/expectations/nvidia/);
# without that folder the run is against no expectations. The uploaded run
# folders hold summary.md, junit.xml, results.json and the failure
# artifacts (report.html too, once vkgate writes it). Read the bench timings
# as ratios between cases of one run.
name: gpu-self-hosted

on:
  push:
    branches: [main]
  workflow_dispatch:
    inputs:
      device:
        description: "vkgate --device (canonical driver name, index or name substring)"
        default: nvidia

env:
  CARGO_TERM_COLOR: always
  DEVICE: ${{ inputs.device || 'nvidia' }}
  VKGATE: target/release/vkgate

jobs:
  gpu:
    runs-on: [self-hosted, gpu]
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4

      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate

      - name: vkgate devices
        run: target/release/vkgate devices

      - name: Default suite, five timed frames per case (validation on)
        run: ci/run-suite.sh --device "$DEVICE" --repeat 5 --out results/gpu

      - name: Fault suite
        if: always()
        env:
          VKGATE_OUT: results/faults
        run: ci/check-faults.sh --device "$DEVICE"

      - name: Bench suite, validation off for timing
        if: always()
        run: ci/run-suite.sh fixtures/bench.toml --device "$DEVICE" --no-validation --repeat 5 --out results/bench

      - name: Upload run folders and reports
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: vkgate-gpu-${{ env.DEVICE }}
          path: results/
          if-no-files-found: warn
