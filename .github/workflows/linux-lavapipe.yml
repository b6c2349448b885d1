# Linux + lavapipe (Mesa's CPU Vulkan driver), with the validation layers.
# The same environment as .ci/run: Debian 12 as root, Rust stable, no GPU.
# The scripts it calls (ci/setup-debian.sh, ci/run-suite.sh,
# ci/check-faults.sh) were run on such a machine; this file itself has not run
# on GitHub Actions yet (see ci/workflows/README.md).
name: linux-lavapipe

on:
  push:
  pull_request:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: always
  XDG_RUNTIME_DIR: /tmp

jobs:
  lavapipe:
    runs-on: ubuntu-latest
    container: rust:1-bookworm
    timeout-minutes: 40
    steps:
      - uses: actions/checkout@v4

      - name: Install Vulkan loader, lavapipe, validation layers, glslang
        run: |
          ci/setup-debian.sh
          ci/setup-debian.sh --check
          command -v jq >/dev/null || (apt-get update -qq && apt-get install -y -qq --no-install-recommends jq >/dev/null)

      - uses: Swatinem/rust-cache@v2

      - name: cargo test --workspace
        run: cargo test --workspace

      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate

      - name: vkgate devices
        run: target/release/vkgate devices

      - name: Default suite on lavapipe
        env:
          VKGATE: target/release/vkgate
        run: ci/run-suite.sh --out results/default

      - name: Fault suite classifies crash / timeout / flake / crash / fail
        if: always()
        env:
          VKGATE: target/release/vkgate
          VKGATE_OUT: results/faults
        run: |
          ci/check-faults.sh
          cat results/faults/summary.md >> "$GITHUB_STEP_SUMMARY"

      - name: Upload run folders
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: vkgate-linux-lavapipe
          path: results/
          if-no-files-found: warn
