#!/bin/sh
# Compiles the GLSL sources to the SPIR-V that the renderer embeds
# (include_bytes!). The .spv files are committed, as ash does; the test
# `shaders_are_fresh` fails when they are stale. Needs glslangValidator
# (Debian: glslang-tools).
set -eu
cd "$(dirname "$0")"
for src in *.vert *.frag; do
    glslangValidator -V --quiet -o "$src.spv" "$src"
done
