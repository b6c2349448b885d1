# Sourced by the ci/*.sh scripts: sets VKGATE to the vkgate binary to run.
# Honours $VKGATE (e.g. VKGATE=target/debug/vkgate); otherwise builds the
# release binary once and uses target/release/vkgate.
if [[ -z "${VKGATE:-}" ]]; then
    VKGATE=target/release/vkgate
    cargo build --release --locked -p vkgate --quiet
fi
if [[ ! -x "$VKGATE" && -x "$VKGATE.exe" ]]; then
    VKGATE="$VKGATE.exe" # Windows (Git Bash)
fi
if [[ ! -x "$VKGATE" ]]; then
    echo "ci: $VKGATE is not an executable (set VKGATE, or unset it to build target/release/vkgate)" >&2
    exit 2
fi
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp}"
