# macOS + MoltenVK (Vulkan over Metal), with Homebrew's loader and layers.
# NOT RUN: there is no macOS machine where this was written. The Homebrew
# formula names and paths below are the documented ones but unverified here,
# and so is whether the hosted runner's (virtual) GPU runs every case.
#
# The device's canonical driver name is `moltenvk`, so expectations are read
# from ci/expectations/moltenvk/ (fails.csv, flakes.txt, skips.txt). That
# folder does not exist yet: until it does, the run is against no
# expectations. Create it from the first run's failures.csv (see README.md,
# "Expectations"), with the reason for each line.
name: macos-moltenvk

on:
  push:
  pull_request:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: always

jobs:
  moltenvk:
    runs-on: macos-14
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4

      - name: Install MoltenVK, the Vulkan loader and validation layers
        run: |
          brew install molten-vk vulkan-loader vulkan-validationlayers jq
          prefix="$(brew --prefix)"
          # Formula versions have put the ICD under etc/ and under share/.
          mvk="$(brew --prefix molten-vk)"
          icd=""
          for d in share etc; do
            [ -f "$mvk/$d/vulkan/icd.d/MoltenVK_icd.json" ] && { icd="$mvk/$d/vulkan/icd.d/MoltenVK_icd.json"; break; }
          done
          layers="$(brew --prefix vulkan-validationlayers)/share/vulkan/explicit_layer.d"
          test -n "$icd" || { echo "no MoltenVK ICD under $mvk/{share,etc}/vulkan/icd.d"; find "$mvk" -name '*icd*.json'; exit 1; }
          {
            echo "VK_ICD_FILENAMES=$icd"
            echo "VK_LAYER_PATH=$layers"
            # ash dlopens libvulkan.dylib; Homebrew's lib folder is not searched by default.
            echo "DYLD_FALLBACK_LIBRARY_PATH=$prefix/lib:/usr/local/lib:/usr/lib"
          } >> "$GITHUB_ENV"

      - uses: Swatinem/rust-cache@v2

      - name: Build vkgate (release)
        run: cargo build --release --locked -p vkgate

      - name: vkgate devices
        run: target/release/vkgate devices

      - name: Default suite on MoltenVK
        env:
          VKGATE: target/release/vkgate
        # The hosted macos-14 runner is an Apple M1: the run behaves as its
        # profile says (no samplerMipLodBias; MSAA 1, 2, 4).
        run: ci/run-suite.sh --device moltenvk --expectations ci/expectations --profile ci/profiles/vp_gpuinfo_apple_m1_0_2_2015_osx_14_3.json --out results/moltenvk

      - name: Fault suite
        if: always()
        env:
          VKGATE: target/release/vkgate
          VKGATE_OUT: results/faults
        run: ci/check-faults.sh --device moltenvk

      - name: Upload run folders
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: vkgate-macos-moltenvk
          path: results/
          if-no-files-found: warn
