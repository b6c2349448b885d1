# Sourced by the device scripts here: `step NAME MAX_S CMD...` runs CMD with
# stdout+stderr in $R/NAME.log, under MAX_S or what is left of BUDGET_S
# (counted from START, less 20 s to pack the results), whichever is less,
# and notes its exit status and time in $R/steps.txt; skipped when less
# than 15 s are left.
step() {
  local name=$1 max=$2; shift 2
  local left=$((BUDGET_S - ($(date +%s) - START) - 20))
  if ((left < 15)); then echo "$name: skipped, ${left}s left" >> "$R/steps.txt"; return; fi
  ((max > left)) && max=$left
  local t0=${EPOCHREALTIME/./}
  timeout "$max" "$@" > "$R/$name.log" 2>&1
  local rc=$? ms=$(((${EPOCHREALTIME/./} - t0) / 1000))
  echo "$name: exit $rc in ${ms} ms (limit ${max} s)" >> "$R/steps.txt"
}

# `device_setup`: the Vulkan loader unpacked from .gl/*.deb, the
# environment, $R made empty, B=.gl/bin/vkgate, and the host described in
# $R/host.txt (lscpu, the GPU, vkgate's device list).
device_setup() {
  R=/tmp/results; rm -rf "$R"; mkdir -p "$R"
  for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
  export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
  B=.gl/bin/vkgate
  { lscpu; nvidia-smi -L; $B devices; } > "$R/host.txt" 2>&1
}
