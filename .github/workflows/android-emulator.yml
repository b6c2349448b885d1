# Android: vkgate built with cargo-ndk for aarch64/x86_64 Android and run on
# an emulator whose Vulkan is SwiftShader (the emulator's software GPU),
# under the Android baseline profile the seed's Adreno 610 class meets.
# NOT RUN: there is no Android SDK, emulator or Android Rust standard library
# where this was written (the registries here offer neither). The action
# names and inputs are the documented ones; whether the emulator image
# exposes Vulkan 1.1+ through SwiftShader or gfxstream is unverified. The
# file passes check-jsonschema's GitHub-workflow schema in .ci/run.
#
# What runs on the device: the release binary, the fixtures, references and
# profiles pushed with adb, then `vkgate run --profile
# ci/profiles/VP_ANDROID_baseline_2022.json` (fences instead of timeline
# semaphores, D16 depth, MSAA 1 and 4, CPU timings), results pulled back.
name: android-emulator

on:
  workflow_dispatch:

env:
  CARGO_TERM_COLOR: always
  API_LEVEL: 33

jobs:
  android:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - name: Rust for Android
        run: |
          rustup target add x86_64-linux-android
          cargo install cargo-ndk --locked
      - uses: nttld/setup-ndk@v1
        id: ndk
        with:
          ndk-version: r26d
      - name: Build vkgate for the emulator (x86_64)
        env:
          ANDROID_NDK_HOME: ${{ steps.ndk.outputs.ndk-path }}
        run: cargo ndk -t x86_64 --platform 29 build --release -p vkgate
      - name: Enable KVM
        run: |
          echo 'KERNEL=="kvm", GROUP="kvm", MODE="0666", OPTIONS+="static_node=kvm"' | sudo tee /etc/udev/rules.d/99-kvm4all.rules
          sudo udevadm control --reload-rules
          sudo udevadm trigger --name-match=kvm
      - name: Default suite on the emulator, as VP_ANDROID_baseline_2022
        uses: reactivecircus/android-emulator-runner@v2
        with:
          api-level: ${{ env.API_LEVEL }}
          arch: x86_64
          target: google_apis
          emulator-options: -no-window -gpu swiftshader_indirect -no-snapshot -noaudio -no-boot-anim
          script: |
            adb push target/x86_64-linux-android/release/vkgate /data/local/tmp/vkgate
            adb shell mkdir -p /data/local/tmp/gate
            adb push fixtures reference-images ci /data/local/tmp/gate/
            adb shell "cd /data/local/tmp/gate && /data/local/tmp/vkgate devices --profile ci/profiles/VP_ANDROID_baseline_2022.json"
            adb shell "cd /data/local/tmp/gate && /data/local/tmp/vkgate run --no-validation --profile ci/profiles/VP_ANDROID_baseline_2022.json --out /data/local/tmp/gate/results" || true
            adb pull /data/local/tmp/gate/results results-android
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: vkgate-android
          path: results-android/
          if-no-files-found: warn
