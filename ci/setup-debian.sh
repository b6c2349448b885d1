#!/usr/bin/env bash
# Installs what vkgate needs on Debian/Ubuntu, and nothing that is already
# there: the Vulkan loader, lavapipe (Mesa's CPU Vulkan driver), the Khronos
# validation layers, glslangValidator (for the shader-freshness test), and
# pkg-config plus a C toolchain when missing. Idempotent and quiet; prints
# what it installed. Uses sudo only when not root.
#
#   ci/setup-debian.sh            install what is missing
#   ci/setup-debian.sh --check    only say what is missing (exit 1 if any)
set -euo pipefail

# chromium-common carries SwiftShader (/usr/lib/chromium/vk_swiftshader_icd.json),
# the second Vulkan implementation the tests judge against lavapipe's envelopes.
# xmllint validates junit.xml; chromium (with node and ci/browser's
# playwright-core) loads report.html in the browser test.
packages=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers glslang-tools chromium-common
  libxml2-utils chromium)
# Build essentials only if cargo would need them (a linker, pkg-config).
command -v cc >/dev/null 2>&1 || packages+=(build-essential)
command -v pkg-config >/dev/null 2>&1 || packages+=(pkg-config)
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

installed() {
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q '^install ok installed$'
}

missing=()
for p in "${packages[@]}"; do
    installed "$p" || missing+=("$p")
done

if [[ "${1:-}" == "--check" ]]; then
    if ((${#missing[@]})); then
        echo "setup-debian: missing: ${missing[*]}"
        exit 1
    fi
    echo "setup-debian: nothing missing"
    exit 0
fi

if ((${#missing[@]} == 0)); then
    echo "setup-debian: nothing to install (${packages[*]} present)"
    exit 0
fi

if [[ $(id -u) -eq 0 ]]; then
    sudo=()
elif command -v sudo >/dev/null 2>&1; then
    sudo=(sudo)
else
    echo "setup-debian: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2
    exit 2
fi

export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq >/dev/null
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup-debian: installed ${missing[*]}"
