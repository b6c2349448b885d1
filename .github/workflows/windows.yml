# Windows with a software Vulkan driver: Mesa's lavapipe as built by
# pal1000/mesa-dist-win, on the Vulkan loader and validation layers of the
# LunarG SDK.
# NOT RUN and UNVERIFIED: there is no Windows machine where this was written.
# The release asset name and the layout inside the archive (x64/ with
# lvp_icd.x86_64.json and vulkan_lvp.dll) follow mesa-dist-win's releases as
# documented; check them when bumping MESA_VERSION. The device is
# `lavapipe`, so ci/expectations/lavapipe/ applies, and the references were
# blessed with Debian's Mesa 22.3.6: a newer Mesa may differ within the
# suite's tolerances, and a difference beyond them is a finding to report,
# not to bless over.
name: windows

on:
  push:
  pull_request:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: always
  MESA_VERSION: "24.2.7"

jobs:
  lavapipe-windows:
    runs-on: windows-latest
    timeout-minutes: 60
    defaults:
      run:
        shell: bash
    steps:
      - uses: actions/checkout@v4

      - name: Install the Vulkan SDK (loader + validation layers)
        uses: jakoch/install-vulkan-sdk-action@v1
        with:
          vulkan_version: latest
          install_runtime: true
          cache: true

      - name: Download Mesa lavapipe for Windows
        run: |
          curl -fsSL -o mesa.7z \
            "https://github.com/pal1000/mesa-dist-win/releases/download/${MESA_VERSION}/mesa3d-${MESA_VERSION}-release-msvc.7z"
          7z x -omesa mesa.7z > /dev/null
          icd="$(cygpath -w "$PWD/mesa/x64/lvp_icd.x86_64.json")"
          test -f mesa/x64/lvp_icd.x86_64.json || { find mesa -name '*lvp*'; exit 1; }
          echo "VK_ICD_FILENAMES=$icd" >> "$GITHUB_ENV"

      - uses: Swatinem/rust-cache@v2

      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate

      - name: vkgate devices
        run: target/release/vkgate devices

      - name: Default suite on lavapipe (Windows)
        env:
          VKGATE: target/release/vkgate
        run: ci/run-suite.sh --device lavapipe --out results/windows

      - name: Fault suite
        if: always()
        env:
          VKGATE: target/release/vkgate
          VKGATE_OUT: results/faults
        run: ci/check-faults.sh --device lavapipe

      - name: Upload run folders
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: vkgate-windows-lavapipe
          path: results/
          if-no-files-found: warn
