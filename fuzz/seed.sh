#!/usr/bin/env bash
# Seeds fuzz/corpus/<target>/ from the repository's fixtures (corpora are not
# committed). Safe to rerun: files are named by content hash. Usage:
#   fuzz/seed.sh            # all targets
#   fuzz/seed.sh mesh_obj   # one target
# Multi-file inputs are "<mesh>\0<companion>" (see src/lib.rs): the mesh's
# mtllib / buffer uri / texture names are rewritten to the names the target
# writes (m.mtl, b.bin, t.png). Each mesh is also seeded unmodified.
set -euo pipefail
cd "$(dirname "$0")"
fixtures=(../fixtures/malformed ../fixtures/box)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(mesh_obj mesh_gltf mesh_glb)

add() { # add <target> <file>: copy stdin-less file into the corpus by hash
    local sum
    sum=$(sha1sum "$2" | cut -c1-40)
    cp "$2" "corpus/$1/$sum"
}

tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT

seed_obj() {
    mkdir -p corpus/mesh_obj
    find "${fixtures[@]}" -type f -iname '*.obj' -print0 | while IFS= read -r -d '' obj; do
        add mesh_obj "$obj"
        local dir mtl
        dir=$(dirname "$obj")
        mtl=$(sed -nE 's/^[[:space:]]*mtllib[[:space:]]+(.*[^[:space:]])[[:space:]]*$/\1/p' "$obj" \
            | head -n1 | tr '\\' '/')
        [ -n "$mtl" ] && [ -f "$dir/$mtl" ] || continue
        {
            sed -E 's/^([[:space:]]*mtllib[[:space:]]+).*/\1m.mtl/' "$obj" | tr -d '\000'
            printf '\000'
            sed -E 's/^([[:space:]]*map_Kd[[:space:]]+(-[^[:space:]]+[[:space:]]+[^[:space:]]+[[:space:]]+)*).*/\1t.png/' "$dir/$mtl"
        } >"$tmp"
        add mesh_obj "$tmp"
    done
    # Every MTL also as the companion of a minimal OBJ that uses its first material.
    find "${fixtures[@]}" -type f -iname '*.mtl' -print0 | while IFS= read -r -d '' mtl; do
        local name
        name=$(sed -nE 's/^[[:space:]]*newmtl[[:space:]]+(.*[^[:space:]])[[:space:]]*$/\1/p' "$mtl" | head -n1)
        {
            printf 'mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl %s\nf 1/1 2/2 3/3\n' "$name"
            printf '\000'
            sed -E 's/^([[:space:]]*map_Kd[[:space:]]+(-[^[:space:]]+[[:space:]]+[^[:space:]]+[[:space:]]+)*).*/\1t.png/' "$mtl"
        } >"$tmp"
        add mesh_obj "$tmp"
    done
}

seed_gltf() {
    mkdir -p corpus/mesh_gltf
    find "${fixtures[@]}" -type f -iname '*.gltf' -print0 | while IFS= read -r -d '' gltf; do
        add mesh_gltf "$gltf"
        local dir bin
        dir=$(dirname "$gltf")
        bin=$(grep -oE '"uri"[[:space:]]*:[[:space:]]*"[^"]*\.bin"' "$gltf" | head -n1 \
            | sed -E 's/.*"([^"]*)"$/\1/' || true)
        {
            sed -E -e 's/("uri"[[:space:]]*:[[:space:]]*)"[^"]*\.bin"/\1"b.bin"/g' \
                -e 's/("uri"[[:space:]]*:[[:space:]]*)"[^":"]*\.(png|jpg|jpeg)"/\1"t.png"/g' \
                "$gltf" | tr -d '\000'
            if [ -n "$bin" ] && [ -f "$dir/$bin" ]; then
                printf '\000'
                cat "$dir/$bin"
            fi
        } >"$tmp"
        add mesh_gltf "$tmp"
    done
}

seed_glb() {
    mkdir -p corpus/mesh_glb
    find "${fixtures[@]}" -type f -iname '*.glb' -print0 | while IFS= read -r -d '' glb; do
        add mesh_glb "$glb"
    done
}

for t in "${targets[@]}"; do
    case "$t" in
        mesh_obj) seed_obj ;;
        mesh_gltf) seed_gltf ;;
        mesh_glb) seed_glb ;;
        *) echo "unknown target $t" >&2; exit 2 ;;
    esac
    echo "corpus/$t: $(find "corpus/$t" -type f | wc -l) files"
done
