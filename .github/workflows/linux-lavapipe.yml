# Linux + lavapipe (Mesa's CPU Vulkan driver), with the validation layers.
# The same environment as .ci/run: Debian 12 as root, Rust stable, no GPU.
# NOT RUN on GitHub Actions: the scripts it calls (ci/setup-debian.sh,
# ci/run-suite.sh, ci/check-faults.sh, vkgate merge/report) were run on such
# a machine, and this file passes check-jsonschema's GitHub-workflow schema
# in .ci/run; the actions' behaviour on GitHub is unverified here.
#
# Jobs: `test` (cargo test --workspace and its opt-in group, as .ci/run); `suite`, the default
# suite as a 3-shard matrix, each uploading its run folder; `merge`, which
# merges the shards (vkgate merge, which warns of a missing shard),
# publishes junit.xml as a check, writes the job summary and, on pull
# requests, compares with the base branch's stored merged run: outcome
# changes and timing changes are reported, never gated (hosted runners are
# too noisy to gate timings on, and the base's run may be missing).
name: linux-lavapipe

on:
  push:
  pull_request:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: always
  XDG_RUNTIME_DIR: /tmp

jobs:
  test:
    runs-on: ubuntu-latest
    container: rust:1-bookworm
    timeout-minutes: 40
    steps:
      - uses: actions/checkout@v4
      - name: Install Vulkan loader, lavapipe, validation layers, glslang, xmllint, Chromium
        run: |
          ci/setup-debian.sh
          ci/setup-debian.sh --check
      - uses: Swatinem/rust-cache@v2
      - name: Browser test driver (playwright-core)
        run: cd ci/browser && npm ci --no-audit --no-fund
      - name: cargo test --workspace
        env:
          CI: "1"
        run: cargo test --workspace
      # The opt-in group of checks of minutes (README): every catalogue
      # fault on lavapipe and SwiftShader, and calibrate clean on both.
      - name: cargo test (opt-in group)
        env:
          CI: "1"
        run: cargo test -p vkgate --test envelope -- --ignored

  suite:
    runs-on: ubuntu-latest
    container: rust:1-bookworm
    timeout-minutes: 40
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3]
    steps:
      - uses: actions/checkout@v4
      - name: Install Vulkan loader, lavapipe, validation layers
        run: ci/setup-debian.sh
      - uses: Swatinem/rust-cache@v2
      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate
      - name: Default suite, shard ${{ matrix.shard }} of 3
        env:
          VKGATE: target/release/vkgate
        # The verdict is the merge job's: a failing shard still uploads.
        run: ci/run-suite.sh --shard ${{ matrix.shard }}/3 --out results/shard-${{ matrix.shard }} || true
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: shard-${{ matrix.shard }}
          path: results/shard-${{ matrix.shard }}/
          if-no-files-found: error

  merge:
    needs: suite
    if: always()
    runs-on: ubuntu-latest
    container: rust:1-bookworm
    timeout-minutes: 30
    permissions:
      contents: read
      checks: write
      actions: read
    steps:
      - uses: actions/checkout@v4
      - uses: Swatinem/rust-cache@v2
      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate
      - uses: actions/download-artifact@v4
        with:
          pattern: shard-*
          path: results/
      - name: Merge the shards
        id: merge
        run: |
          status=0
          target/release/vkgate merge results/shard-* --out results/merged || status=$?
          cat results/merged/summary.md >> "$GITHUB_STEP_SUMMARY" || true
          echo "status=$status" >> "$GITHUB_OUTPUT"
      - name: Publish junit.xml
        if: always()
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: results/merged/junit.xml
          check_name: vkgate default suite (lavapipe)
          include_passed: false
      - name: Base branch's stored run
        if: github.event_name == 'pull_request'
        continue-on-error: true
        uses: dawidd6/action-download-artifact@v6
        with:
          workflow: linux-lavapipe.yml
          branch: ${{ github.base_ref }}
          name: vkgate-merged
          path: base/
      - name: Against the base branch (reported, not gated)
        if: github.event_name == 'pull_request'
        continue-on-error: true
        run: |
          if [ -f base/results.json ]; then
            {
              echo "## Against ${{ github.base_ref }}"
              target/release/vkgate report results/merged base --allow-mismatch || true
            } >> "$GITHUB_STEP_SUMMARY"
          else
            echo "No stored run of ${{ github.base_ref }} to compare with." >> "$GITHUB_STEP_SUMMARY"
          fi
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: vkgate-merged
          path: results/merged/
      - name: Verdict
        run: exit "${{ steps.merge.outputs.status }}"

  faults:
    runs-on: ubuntu-latest
    container: rust:1-bookworm
    timeout-minutes: 30
    steps:
      - uses: actions/checkout@v4
      - name: Install Vulkan loader, lavapipe, validation layers
        run: ci/setup-debian.sh
      - uses: Swatinem/rust-cache@v2
      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate
      - name: Fault suite classifies crash / timeout / flake / fail
        env:
          VKGATE: target/release/vkgate
          VKGATE_OUT: results/faults
        run: |
          ci/check-faults.sh
          cat results/faults/summary.md >> "$GITHUB_STEP_SUMMARY"
