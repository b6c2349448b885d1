#!/usr/bin/env python3
"""Fault detection of the envelope comparison, per device and fixture.

Runs fixtures/default.toml (the default suite, compare = envelope) once
plain and once per injected fault kind, on the device the environment
selects (VK_DRIVER_FILES), and tabulates which cases each fault failed.
Usage: faults.py LABEL OUT.md   (with target/release/vkgate built)
`vkgate calibrate` scores the same faults with every method; this table
is the suite as `vkgate run` judges it, at every thread count and pass.
"""
import collections, json, shutil, subprocess, sys

KINDS = ["drop-secondary", "viewport-shift=1px", "viewport-shift=0.5px", "lod-bias=2",
         "nearest", "v-flip", "drop-draw", "clear-off=8", "block", "swap-rb",
         "resolve-one-sample", "depth-off", "depth-reversed", "cull-wrong-face",
         "srgb-skip", "srgb-double", "material-swap"]
label, out = sys.argv[1], sys.argv[2]
rows = []
for kind in [None] + KINDS:
    d = f"/tmp/cal-{label}-{kind or 'plain'}"
    cmd = ["target/release/vkgate", "run", "fixtures/default.toml", "--no-validation",
           "--reruns", "0", "--force", "--out", d] + (["--inject", kind] if kind else [])
    shutil.rmtree(d, ignore_errors=True)  # never read an older run's results
    rc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE).returncode
    if rc not in (0, 1):
        sys.exit(f"{' '.join(cmd)}: exit {rc}")
    r = json.load(open(f"{d}/results.json"))
    per = collections.defaultdict(lambda: [0, 0])
    for c in r["cases"]:
        if c["outcome"] == "skip":
            continue
        f = c["key"]["fixture"]
        per[f][1] += 1
        # A defect listed in the device's fails.csv is not a false alarm.
        listed = kind is None and c.get("verdict") == "expected-fail"
        per[f][0] += c["outcome"] != "pass" and not listed
    device = f'{r["header"]["device"]["driver"]} {r["header"]["device"]["driver_version"]}'
    rows.append((kind or "none (legal)", dict(per)))
fixtures = sorted({f for _, p in rows for f in p})
with open(out, "w") as o:
    o.write(f"# Envelope comparison against injected faults on {device}\n\n")
    o.write("Cases failed / run per fixture (`fixtures/default.toml`: the default suite with "
            "its envelope compare). "
            "For `none` a failure is a false alarm (cases the device's fails.csv lists are not counted); "
            "for a fault a pass is a miss.\n\n")
    o.write("| injected | " + " | ".join(fixtures) + " |\n|---|" + "---:|" * len(fixtures) + "\n")
    for kind, per in rows:
        o.write(f"| {kind} | " + " | ".join(f"{per.get(f,[0,0])[0]} / {per.get(f,[0,0])[1]}" for f in fixtures) + " |\n")
print(open(out).read())
