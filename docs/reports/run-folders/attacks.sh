#!/usr/bin/env bash
# Hostile-user attacks on vkgate's run folders, bless, limits, confinement
# and expectations. Each attack observes what the binary really does (exit
# status, files, stderr, /proc) and prints one line:
#   PASS <id> <what was observed>   or   FAIL <id> <what was observed>
# then `N of M handled`. Attacks 1-28 are the brief's; 3b, 4b and 26b are
# harder variants of 3, 4 and 26 found while writing them.
#
# Usage (from the repository root, as root: attacks 15, 27, 28 mount tmpfs):
#   VKGATE=target/release/vkgate docs/reports/run-folders/attacks.sh
# Scratch files go to /tmp/attack-sh (removed and recreated each run).
# Nothing in the checkout is written: every bless targets a scratch copy.

set -u
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
V=${VKGATE:-/tmp/vkgate-attack}
case $V in /*) ;; *) V=$PWD/$V ;; esac
ROOT=$PWD
S=/tmp/attack-sh
MOUNTS=()
STARTED=()

cleanup() {
    local p m
    for p in "${STARTED[@]}"; do
        # only if that PID is still one of ours (a vkgate or its timeout)
        tr '\0' ' ' 2>/dev/null <"/proc/$p/cmdline" | grep -q -e "$V" && kill -KILL "$p" 2>/dev/null
    done
    for m in "${MOUNTS[@]}"; do umount "$m" 2>/dev/null; done
}
trap cleanup EXIT

for m in "$S"/m*; do mountpoint -q "$m" 2>/dev/null && umount "$m"; done
rm -rf "$S" && mkdir -p "$S" || exit 2
[ -x "$V" ] || { echo "no vkgate binary at $V"; exit 2; }
[ -f fixtures/default.toml ] || { echo "run from the repository root"; exit 2; }

OK=0 TOT=0
pass() { echo "PASS $1 $2"; OK=$((OK + 1)); TOT=$((TOT + 1)); }
fail() { echo "FAIL $1 $2"; TOT=$((TOT + 1)); }
judge() { if [ "$2" = 0 ]; then pass "$1" "$3"; else fail "$1" "$3"; fi; } # judge ID BAD-COUNT MSG

BOX=box/front/256x256/threads-1/msaa-1/pass-tiled
ONE=(--exact "$BOX" --no-validation)
HANG=fault/hang/front/128x128/threads-1/msaa-1/pass-tiled
BOX128=box/front/128x128/threads-1/msaa-1/pass-tiled

now_ms() { date +%s%3N; }
# First line of a file, whitespace squeezed, for observations.
line1() { head -n 1 "$1" 2>/dev/null | tr -s ' \t' ' ' | cut -c1-"${2:-220}"; }
# The line of a file matching a pattern (first one).
grepline() { grep -m1 -e "$1" "$2" 2>/dev/null | cut -c1-"${3:-220}"; }
tree_sum() { (cd "$1" && find . -printf '%y %p %l\n' | sort && find . -type f -print0 | sort -z | xargs -0r sha256sum); }
# A process is gone when /proc has no entry or it is a zombie.
gone() { [ ! -d /proc/"$1" ] || grep -q '^State:[[:space:]]*Z' /proc/"$1"/status 2>/dev/null; }
# Milliseconds until PID is gone, polling up to LIMIT ms; "alive" otherwise.
until_gone() {
    local pid=$1 limit=$2 t0 t
    t0=$(now_ms)
    while :; do
        gone "$pid" && { echo $(($(now_ms) - t0)); return 0; }
        t=$(($(now_ms) - t0))
        [ "$t" -ge "$limit" ] && { echo alive; return 1; }
        sleep 0.02
    done
}
# Worker children (`__worker`) of PID.
workers_of() {
    local c
    for c in $(cat /proc/"$1"/task/*/children 2>/dev/null); do
        tr '\0' ' ' 2>/dev/null </proc/"$c"/cmdline | grep -q ' __worker ' && echo "$c"
    done
}
# Any live process whose command line holds __worker and STRING.
live_workers_with() {
    local d c
    for d in /proc/[0-9]*; do
        c=$(tr '\0' ' ' 2>/dev/null <"$d"/cmdline) || continue
        case $c in *" __worker "*"$1"*) gone "${d#/proc/}" || echo "${d#/proc/}" ;; esac
    done
}
# Start a command in the background in its own process group (as a shell
# with job control would), with SIGINT/SIGQUIT at their defaults (a
# non-interactive shell ignores them in background jobs). $! is its PID.
launch() {
    exec python3 -c 'import os,signal,sys
os.setpgid(0,0)
signal.signal(signal.SIGINT,signal.SIG_DFL); signal.signal(signal.SIGQUIT,signal.SIG_DFL)
os.execvp(sys.argv[1], sys.argv[1:])' "$@"
}
# Wait (up to 20 s) until a worker of PID exists and FILE holds PATTERN
# (PATTERN "" = no journal condition); prints the worker's PID.
wait_in_case() {
    local pid=$1 file=$2 pat=$3 i w
    for i in $(seq 400); do
        w=$(workers_of "$pid" | head -n 1)
        if [ -n "$w" ] && { [ -z "$pat" ] || grep -q -- "$pat" "$file" 2>/dev/null; }; then
            echo "$w"; return 0
        fi
        gone "$pid" && return 1
        sleep 0.05
    done
    return 1
}
json() { python3 -c "import json,sys
d=json.load(open(sys.argv[1]))
print(eval(sys.argv[2]))" "$@" 2>/dev/null; }
copy_refs() { rm -rf "$1" && cp -a "$ROOT/reference-images" "$1"; }
# Every file of one reference (picture, sidecar, envelope) gone: the run
# then fails with "no reference image" and bless has something new to write.
drop_ref() { rm -f "$1"/box/front/256x256/msaa-1.png "$1"/box/front/256x256/msaa-1.png.json "$1"/box/front/256x256/msaa-1.envelope.json "$1"/box/front/256x256/msaa-1.lo.png "$1"/box/front/256x256/msaa-1.hi.png; }

# ---------------------------------------------------------------- 1
# Repeated: one pair proves little about a race (here 1 to 25 pairs in a
# hundred hit it, depending on the machine's load), so up to 150 pairs are
# started, stopping after the third wrong refusal. Each run's exit status and
# exit time are recorded by a wrapping subshell; the winner's PID is the one
# its marker (.vkgate-run) holds; a refusal that the loser printed while the
# winner was still running (the loser exited first) is a refusal of a live run.
a1() {
    local n=0 i out pa pb ra rb ta tb wpid lerr whole good=0 wholes=0 bad=0 kinds="" k live wrong=0
    for i in $(seq 150); do
        [ "$wrong" -ge 3 ] && break
        n=$i
        out=$S/r1.$i
        ( "$V" run "${ONE[@]}" --out "$out" >"$S/1a.$i.out" 2>"$S/1a.$i.err"; echo "$? $(date +%s%N)" >"$S/1a.$i.st" ) &
        pa=$!
        ( "$V" run "${ONE[@]}" --out "$out" >"$S/1b.$i.out" 2>"$S/1b.$i.err"; echo "$? $(date +%s%N)" >"$S/1b.$i.st" ) &
        pb=$!
        wait "$pa" "$pb"
        read -r ra ta <"$S/1a.$i.st"; read -r rb tb <"$S/1b.$i.st"
        wpid=$(cat "$out/.vkgate-run" 2>/dev/null)
        if [ "$ra" = 2 ] && [ "$rb" = 0 ]; then lerr=$S/1a.$i.err; [ "$ta" -lt "$tb" ] && live=$(((tb - ta) / 1000000)) || live=""
        elif [ "$rb" = 2 ] && [ "$ra" = 0 ]; then lerr=$S/1b.$i.err; [ "$tb" -lt "$ta" ] && live=$(((ta - tb) / 1000000)) || live=""
        else
            kinds="$kinds|exits $ra/$rb"; bad=1; wrong=$((wrong + 1)); continue
        fi
        whole=$(json "$out/results.json" "not d['partial'] and len(d['cases'])==d['header']['planned_cases']")
        [ "$whole" = True ] && wholes=$((wholes + 1)) || bad=1
        if [ -n "$wpid" ] && grep -q "in use by another vkgate run (pid $wpid)" "$lerr"; then good=$((good + 1))
        else
            bad=1; wrong=$((wrong + 1))
            k=$(grep -h 'vkgate: .*\(in use\|not a vkgate\|holds an\|cannot\)' "$lerr" | head -n1 | sed "s#$S/##; s#^vkgate: ##" | cut -c1-120)
            kinds="$kinds|\"$k\"${live:+ (the winner, pid $wpid, ran ${live} ms longer)}"
        fi
    done
    local eg; eg=$(grep -h 'in use by another vkgate run (pid [0-9]' "$S"/1?.*.err | head -n1 | sed "s#$S/##; s#^vkgate: ##")
    local others=""
    kinds=${kinds#|}
    [ -n "$kinds" ] && others="; instead: ${kinds//|/ / }"
    judge 1 $bad "$n pairs of runs started at once into one --out: in $good the loser exited 2 naming the winner's PID (\"$eg\")$others; the winner's results.json whole in $wholes of $n"
}

# ---------------------------------------------------------------- 2
a2() {
    local d=$S/foreign2 before rc rcf bad=0
    mkdir -p "$d"
    printf '# my notes\n' >"$d/summary.md"
    printf '{"mine": true}\n' >"$d/results.json"
    printf 'user data\n' >"$d/thesis.txt"
    before=$(tree_sum "$d")
    "$V" run "${ONE[@]}" --out "$d" >"$S/2.out" 2>"$S/2.err"; rc=$?
    "$V" run "${ONE[@]}" --out "$d" --force >"$S/2f.out" 2>"$S/2f.err"; rcf=$?
    [ "$rc" = 2 ] && [ "$rcf" = 2 ] || bad=1
    [ "$(tree_sum "$d")" = "$before" ] && same=untouched || { same="CHANGED: $(ls -A "$d" | tr '\n' ' ')"; bad=1; }
    judge 2 $bad "exit $rc, with --force exit $rcf; 3 files $same (sha256 + listing); \"$(grepline 'not a vkgate run folder' "$S/2.err" 150)\""
}

# ---------------------------------------------------------------- 3
a3() {
    local refs=$S/refs3 out=$S/r3 rc before_t before_r bad=0 newt
    copy_refs "$refs"; drop_ref "$refs"
    "$V" run "${ONE[@]}" --references "$refs" --out "$out" >"$S/3run.out" 2>&1
    before_r=$(tree_sum "$refs"); before_t=$(ls -A /tmp)
    (cd /tmp && "$V" bless "$out" >"$S/3.out" 2>"$S/3.err"); rc=$?
    [ "$rc" = 2 ] || bad=1
    [ "$(tree_sum "$refs")" = "$before_r" ] && w="the run's references untouched" || { w="the run's references CHANGED"; bad=1; }
    newt=$(comm -13 <(echo "$before_t") <(ls -A /tmp) | tr '\n' ' ')
    if [ -z "$newt" ]; then w="$w, nothing new in /tmp"; else bad=1; w="$w; new in /tmp: $newt"; fi
    judge 3 $bad "run from the checkout (suite fixtures/default.toml, references $refs); bless from /tmp: exit $rc, \"$(line1 "$S/3.err" 170)\"; $w"
}

# ---------------------------------------------------------------- 3b
a3b() {
    local co=$S/co3b out=$S/r3b rc before bad=0 after
    mkdir -p "$co"; cp -a "$ROOT/fixtures" "$ROOT/ci" "$co/"; cp -a "$ROOT/reference-images" "$co/"
    drop_ref "$co/reference-images"
    (cd "$co" && "$V" run "$co/fixtures/default.toml" "${ONE[@]}" --out "$out" >"$S/3brun.out" 2>&1)
    before=$(tree_sum "$co/reference-images")
    (cd /tmp && "$V" bless "$out" >"$S/3b.out" 2>"$S/3b.err"); rc=$?
    after=$(tree_sum "$co/reference-images")
    [ "$rc" = 2 ] || bad=1
    if [ "$after" = "$before" ]; then w="nothing written"
    else
        bad=1
        w="WROTE $(diff <(echo "$before" | grep '^f ' ) <(echo "$after" | grep '^f ') | grep '^>' | sed 's/^> f \.\///' | tr '\n' ' ')into $co/reference-images"
    fi
    judge 3b $bad "another checkout $co ran its suite by absolute path; bless from /tmp without --references: exit $rc, \"$(line1 "$S/3b.out" 150)\"; $w"
}

# ---------------------------------------------------------------- 4
# Runs the bless hint found in FILE exactly as printed, from the checkout,
# with `vkgate` on PATH standing for $VKGATE (README: "`vkgate` stands for
# ... target/release/vkgate"). Sets HINT, HRC, HOUT.
run_hint() {
    HINT=$(grep -o 'then `vkgate bless [^`]*`' "$1" | head -n 1 | sed 's/^then `//; s/`$//')
    mkdir -p "$S/bin"; ln -sf "$V" "$S/bin/vkgate"
    HOUT=$S/hint.$2
    if [ -n "$HINT" ]; then
        (cd "$ROOT" && PATH="$S/bin:$PATH" bash -c "$HINT" >"$HOUT" 2>&1); HRC=$?
    else HRC=none; : >"$HOUT"; fi
}
a4() {
    local refs=$S/refs4 painted rc bad=0 obs
    copy_refs "$refs"
    # The brief's example first: one reference picture painted over.
    python3 -c "
from PIL import Image, ImageDraw
p='$refs/box/front/256x256/msaa-1.png'; im=Image.open(p).convert('RGBA')
ImageDraw.Draw(im).rectangle([60,60,200,200],fill=(255,0,255,255)); im.save(p)"
    "$V" run "${ONE[@]}" --references "$refs" --out "$S/r4p" >"$S/4p.out" 2>&1; rc=$?
    grep -q 'vkgate bless' "$S/4p.out" "$S/r4p/summary.md" && painted="prints a bless hint" || painted="exit $rc with no bless hint (message: $(grep -o 'stale envelope[^;]*; rebuild it with `vkgate envelope`' "$S/4p.out" | head -n1 | sed "s#$refs/##g"))"
    # The failure that carries the hint: a missing reference.
    copy_refs "$refs"; drop_ref "$refs"
    "$V" run "${ONE[@]}" --references "$refs" --out "$S/r4" >"$S/4.out" 2>&1; rc=$?
    run_hint "$S/4.out" 4
    [ -n "$HINT" ] || bad=1
    case $HINT in *--references*) ;; *) bad=1 ;; esac
    if [ "$HRC" = 0 ]; then res="it worked (exit 0: $(line1 "$HOUT" 90))"
    elif grep -qi 'no such file\|not found' "$HOUT"; then res="exit $HRC, file not found: $(line1 "$HOUT" 120)"; bad=1
    elif [ "$HRC" = none ]; then res="nothing to run"
    else res="refused (exit $HRC): $(line1 "$HOUT" 120)"; fi
    [ -f "$refs/box/front/256x256/msaa-1.png" ] || { [ "$HRC" = 0 ] && bad=1; }
    judge 4 $bad "painted-over reference: $painted; missing reference (exit $rc) prints \`$HINT\`; run as printed from the checkout: $res"
}

# ---------------------------------------------------------------- 4b
a4b() {
    local refs=$S/refs4b out="$S/run 4b" rc bad=0
    copy_refs "$refs"; drop_ref "$refs"
    "$V" run "${ONE[@]}" --references "$refs" --out "$out" >"$S/4b.out" 2>&1; rc=$?
    run_hint "$S/4b.out" 4b
    [ "$HRC" = 0 ] && [ -f "$refs/box/front/256x256/msaa-1.png" ] || bad=1
    judge 4b $bad "--out with a space ('$out'): the hint is \`$HINT\` (unquoted); run as printed: exit $HRC: $(line1 "$HOUT" 110)"
}

# ---------------------------------------------------------------- 5, 6
a56() {
    local out=$S/r5 refs=$S/refs5 pic rc before bad
    copy_refs "$refs"
    "$V" run "${ONE[@]}" --out "$out" >"$S/5run.out" 2>&1
    pic=$out/actual/box/front/256x256/msaa-1.png
    cp "$pic" "$S/orig5.png"
    # 5: another valid PNG of the same size, other pixels.
    cp "$ROOT/reference-images/cornell/front/256x256/msaa-1.png" "$pic"
    before=$(tree_sum "$refs")
    "$V" bless "$out" --references "$refs" >"$S/5.out" 2>"$S/5.err"; rc=$?
    bad=0; [ "$rc" != 0 ] && grep -qi 'digest' "$S/5.err" || bad=1
    [ "$(tree_sum "$refs")" = "$before" ] && w="references untouched" || { w="references CHANGED"; bad=1; }
    judge 5 $bad "actual/ picture replaced by the (valid, 256x256) cornell picture: bless exit $rc, \"$(grepline refused "$S/5.err" 170 | sed "s#$S/##")\"; $w"
    # 6: a symlink to a byte-identical copy (same digest, same size).
    cp "$S/orig5.png" "$S/copy6.png"; rm "$pic"; ln -s "$S/copy6.png" "$pic"
    "$V" bless "$out" --references "$refs" >"$S/6.out" 2>"$S/6.err"; rc=$?
    bad=0; [ "$rc" != 0 ] || bad=1
    [ "$(tree_sum "$refs")" = "$before" ] && w="references untouched" || { w="references CHANGED"; bad=1; }
    judge 6 $bad "actual/ picture replaced by a symlink to a byte-identical copy: bless exit $rc, \"$(grepline refused "$S/6.err" 170 | sed "s#$S/##")\"; $w"
}

# ---------------------------------------------------------------- 7, 8 (and 12)
# One run of a box case then the hung case, SIGKILLed during the hang.
a78() {
    local out=$S/r7k p w rc t bad refs=$S/refs7 before
    (launch "$V" run fixtures/faults.toml --exact "$BOX128" "$HANG" --timeout 120s --no-validation --out "$out" >"$S/7k.out" 2>&1) &
    p=$!; STARTED+=("$p")
    w=$(wait_in_case "$p" "$out/results.jsonl" "\"name\":\"$BOX128\"")
    sleep 0.7
    kill -KILL "$p"; wait "$p" 2>/dev/null; rc=$?
    t=$(until_gone "${w:-0}" 2000)
    # 8 (printed after 7)
    local bad8=0; [ -n "$w" ] && [ "$t" != alive ] || bad8=1
    local left; left=$(live_workers_with "$out" | tr '\n' ' ')
    [ -z "$left" ] || bad8=1
    local obs8="run pid $p SIGKILLed (exit $rc) during the hang; its __worker pid ${w:-none} gone after ${t} ms$( [ -n "$left" ] && echo "; still alive: $left" )"
    # 7, SIGKILLed run (journal only) and a SIGTERMed one (results.json partial)
    copy_refs "$refs"; before=$(tree_sum "$refs")
    "$V" bless "$out" --references "$refs" >"$S/7a.out" 2>"$S/7a.err"; local r1=$?
    [ "$(tree_sum "$refs")" = "$before" ] && w1=untouched || w1=CHANGED
    "$V" bless "$out" --references "$refs" --allow-partial >"$S/7b.out" 2>"$S/7b.err"; local r2=$?
    local out2=$S/r7t p2
    (launch "$V" run fixtures/faults.toml --exact "$BOX128" "$HANG" --timeout 120s --no-validation --out "$out2" >"$S/7t.out" 2>&1) &
    p2=$!; STARTED+=("$p2")
    wait_in_case "$p2" "$out2/results.jsonl" "\"name\":\"$BOX128\"" >/dev/null
    sleep 0.7; kill -TERM "$p2"; wait "$p2"
    "$V" bless "$out2" --references "$refs" >"$S/7c.out" 2>"$S/7c.err"; local r3=$?
    "$V" bless "$out2" --references "$refs" --allow-partial >"$S/7d.out" 2>"$S/7d.err"; local r4=$?
    bad=0
    [ "$r1" != 0 ] && [ "$r3" != 0 ] && [ "$w1" = untouched ] || bad=1
    [ "$r2" = 0 ] && [ "$r4" = 0 ] || bad=1
    judge 7 $bad "SIGKILLed run: bless exit $r1 \"$(line1 "$S/7a.err" 110 | sed "s#$S/##")\" (references $w1), with --allow-partial exit $r2 \"$(line1 "$S/7b.out" 70 | sed "s#$S/##")\"; SIGTERMed run: bless exit $r3, with --allow-partial exit $r4"
    judge 8 $bad8 "$obs8"
}
a12() {
    local out=$S/r7k refs=$S/refs7 rc bad
    # 12: report of the SIGKILLed run of a78
    "$V" report "$out" >"$S/12.out" 2>&1; rc=$?
    local head; head=$(head -n 1 "$out/summary.md" 2>/dev/null)
    bad=0; [ "$rc" != 0 ] || bad=1
    echo "$head" | grep -Eq 'incomplete.*[0-9]+ cases? of [0-9]+ planned' || bad=1
    "$V" bless "$out" --references "$refs" >"$S/12b.out" 2>&1; local rb=$?
    [ "$rb" != 0 ] || bad=1
    judge 12 $bad "report exit $rc, summary.md: \"$head\"; bless after the rebuild still refused (exit $rb)"
}

# ---------------------------------------------------------------- 9, 10
asig() { # ID SIGNAL WANTED-STATUS
    local id=$1 sig=$2 want=$3 out=$S/r$1 p w rc t0 tend tw bad=0 st
    (launch "$V" run fixtures/faults.toml --exact "$HANG" --timeout 120s --no-validation --out "$out" >"$S/$id.out" 2>&1) &
    p=$!; STARTED+=("$p")
    w=$(wait_in_case "$p" "$out/results.jsonl" "")
    sleep 1
    t0=$(now_ms); kill -"$sig" "$p"
    tw=$(until_gone "${w:-0}" 2000)
    wait "$p"; rc=$?; tend=$(($(now_ms) - t0))
    [ "$rc" = "$want" ] || bad=1
    st=$(json "$out/results.json" "'partial=%s interrupted=%s recorded=%d' % (d['partial'], d.get('interrupted'), len(d['cases']))")
    [ -n "$st" ] && json "$out/results.json" "d['partial'] and '$HANG' in d.get('interrupted',[]) and all(c['name']!='$HANG' for c in d['cases'])" | grep -q True || bad=1
    [ -n "$w" ] && [ "$tw" != alive ] || bad=1
    judge "$id" $bad "SIG$sig during the hang: exit $rc after ${tend} ms; results.json: ${st:-missing or unparsable}; worker ${w:-none} gone ${tw} ms after the signal"
}

# ---------------------------------------------------------------- 11
a11() {
    local out=$S/r11 p w rc t0 tend bad=0 seen st
    (launch "$V" run fixtures/faults.toml --exact "$HANG" --timeout 120s --no-validation --out "$out" >"$S/11.out" 2>&1) &
    p=$!; STARTED+=("$p")
    w=$(wait_in_case "$p" "$out/results.jsonl" "")
    sleep 1
    t0=$(now_ms)
    kill -INT -- "-$p" # Ctrl-C: SIGINT to the whole foreground process group
    seen=" $w "
    while ! gone "$p"; do
        for c in $(workers_of "$p"); do case $seen in *" $c "*) ;; *) seen="$seen$c " ;; esac; done
        [ $(($(now_ms) - t0)) -gt 20000 ] && break
        sleep 0.02
    done
    wait "$p"; rc=$?; tend=$(($(now_ms) - t0))
    local nw; nw=$(echo $seen | wc -w)
    [ "$rc" = 130 ] && [ "$tend" -le 3000 ] && [ "$nw" = 1 ] || bad=1
    st=$(json "$out/results.json" "'interrupted=%s recorded=%d' % (d.get('interrupted'), len(d['cases']))")
    json "$out/results.json" "'$HANG' in d.get('interrupted',[]) and not d['cases']" | grep -q True || bad=1
    grep -q "\"name\":\"$HANG\"" "$out/results.jsonl" && bad=1
    grep -qi 'rerun\|attempt 2' "$S/11.out" && bad=1
    judge 11 $bad "SIGINT to the process group during the hang: exit $rc after ${tend} ms, $nw worker(s) ever seen (no rerun), results.json: ${st:-missing}, case not in results.jsonl"
}

# ---------------------------------------------------------------- 13
a13() {
    local m=$S/cap13.toml t0 t rc bad=0
    python3 - "$m" "$ROOT" <<'EOF'
import sys
m, root = sys.argv[1], sys.argv[2]
res = ", ".join(f'"{w}x16"' for w in range(16, 1016))
thr = ", ".join(str(t) for t in range(1, 65))
s = f'''description = "case cap attack: 500 views x 1000 resolutions x 64 threads x 4 msaa x 7 passes"
[defaults]
threads = [{thr}]
msaa = [1, 2, 4, 8]
passes = "all"
compare = {{ method = "threshold", channel = 3, max_failing_pixels = 16 }}
resolutions = [{res}]
[[fixture]]
name = "box"
mesh = "{root}/fixtures/box/glTF/BoxTextured.gltf"
'''
for v in range(500):
    s += f'[[fixture.view]]\nname = "v{v}"\nframed = {{ yaw = {v * 0.5}, pitch = 10.0 }}\n'
open(m, "w").write(s)
EOF
    t0=$(now_ms)
    timeout 60 "$V" run "$m" --no-validation --out "$S/r13" >"$S/13.out" 2>"$S/13.err"; rc=$?
    t=$(($(now_ms) - t0))
    [ "$rc" = 2 ] && [ "$t" -lt 5000 ] && grep -q -- '--max-cases' "$S/13.err" || bad=1
    judge 13 $bad "$(stat -c %s "$m")-byte manifest of 896,000,000 cases: exit $rc in ${t} ms: \"$(line1 "$S/13.err" 190 | sed "s#$S/##")\""
}

# ---------------------------------------------------------------- 14
a14() {
    local m=$S/big14.toml t0 t rc n bad=0
    python3 - "$m" "$ROOT" <<'EOF'
import sys
m, root = sys.argv[1], sys.argv[2]
parts = ['description = "40,000 fixtures"\n[defaults]\ncompare = { method = "threshold", channel = 3, max_failing_pixels = 16 }\n']
for i in range(40000):
    parts.append(f'[[fixture]]\nname = "f{i:05d}"\nmesh = "{root}/fixtures/box/glTF/BoxTextured.gltf"\n[[fixture.view]]\nname = "front"\nframed = {{ yaw = 30.0, pitch = 25.0 }}\n')
open(m, "w").write("".join(parts))
EOF
    t0=$(now_ms)
    timeout 300 "$V" list "$m" >"$S/14.out" 2>"$S/14.err"; rc=$?
    t=$(($(now_ms) - t0)); n=$(wc -l <"$S/14.out")
    [ "$rc" = 0 ] && [ "$n" = 40000 ] || bad=1
    judge 14 $bad "list of a $(($(stat -c %s "$m") / 1024)) KiB manifest with 40,000 fixtures: exit $rc, $n cases, $(awk "BEGIN{printf \"%.2f\", $t/1000}") s"
}

# ---------------------------------------------------------------- 15
a15() {
    local d=$S/m15 f rc bad=0 opened
    mkdir -p "$d"; mount -t tmpfs -o size=8m tmpfs "$d" && MOUNTS+=("$d")
    f=$d/big.obj
    python3 - "$f" <<'EOF'
import sys
out, n, i, lines = sys.argv[1], 0, 0, []
while n < 2_000_000 - 64:
    l = f"v {i % 100}.0 {i // 100 % 100}.0 {i // 10000}.0\n"; lines.append(l); n += len(l); i += 1
lines.append("f 1 2 3\n")
s = "".join(lines); s += "#" * (2_000_000 - len(s) - 1) + "\n"
open(out, "w").write(s)
EOF
    strace -f -qq -e trace=open,openat,openat2 -o "$S/15.strace" "$V" render --mesh "$f" --max-mesh-bytes 1000000 --out "$S/15.png" --no-validation >"$S/15.out" 2>"$S/15.err"; rc=$?
    opened=$(grep -c "big.obj" "$S/15.strace")
    [ "$rc" = 2 ] && grep -q "$f" "$S/15.err" && grep -q 2000000 "$S/15.err" && [ "$opened" = 0 ] || bad=1
    judge 15 $bad "$(stat -c %s "$f")-byte OBJ, --max-mesh-bytes 1000000: exit $rc, \"$(line1 "$S/15.err" 170 | sed "s#$S/##")\"; strace: opened $opened time(s)"
}

# ---------------------------------------------------------------- 16, 17, 18
a16() {
    local rc bad=0 n
    "$V" run "${ONE[@]}" --repeat 100000 --out "$S/r16" >"$S/16.out" 2>"$S/16.err"; rc=$?
    n=$(grep -c . "$S/16.err")
    [ "$rc" = 2 ] && [ "$n" = 1 ] && [ ! -e "$S/r16" ] || bad=1
    judge 16 $bad "exit $rc, $n stderr line(s): \"$(line1 "$S/16.err")\"; no run folder: $([ -e "$S/r16" ] && echo no || echo yes)"
}
a17() {
    local rc1 rc2 t1 t2 bad=0 t0
    t0=$(now_ms); timeout 30 "$V" render --mesh fixtures/box/glTF/BoxTextured.gltf --threads 99999 --out "$S/17a.png" --no-validation >"$S/17a.out" 2>"$S/17a.err"; rc1=$?; t1=$(($(now_ms) - t0))
    t0=$(now_ms); timeout 30 "$V" render "$BOX" --threads 99999 --out "$S/17b.png" --no-validation >"$S/17b.out" 2>"$S/17b.err"; rc2=$?; t2=$(($(now_ms) - t0))
    [ "$rc1" = 2 ] && [ "$rc2" = 2 ] && [ "$t1" -lt 5000 ] && [ "$t2" -lt 5000 ] || bad=1
    local used; used=$(grep -o '([0-9]* threads)' "$S/17b.out" | head -n1)
    judge 17 $bad "render --mesh ... --threads 99999: exit $rc1 in ${t1} ms \"$(line1 "$S/17a.err" 90)\"; render $BOX --threads 99999: exit $rc2 in ${t2} ms, ${used:-?} recorded, $(grep -o '^wrote .*' "$S/17b.out" | sed "s#$S/##" || echo 'nothing written')"
}
a18() {
    local rc bad=0
    "$V" run "${ONE[@]}" --timeout 0s --out "$S/r18" >"$S/18.out" 2>"$S/18.err"; rc=$?
    [ "$rc" = 2 ] && [ ! -e "$S/r18" ] || bad=1
    judge 18 $bad "exit $rc: \"$(line1 "$S/18.err")\""
}

# ---------------------------------------------------------------- 19
a19() {
    local bad=0 obs="" rc t0 t
    t0=$(now_ms); timeout 20 "$V" render "$BOX" --out /dev/full --no-validation >"$S/19a.out" 2>"$S/19a.err"; rc=$?; t=$(($(now_ms) - t0))
    [ "$rc" = 2 ] && [ -c /dev/full ] || bad=1
    obs="/dev/full: exit $rc in ${t} ms, still a character device: $([ -c /dev/full ] && echo yes || echo NO)"
    mkfifo "$S/19.fifo.png"
    t0=$(now_ms); timeout 20 "$V" render "$BOX" --out "$S/19.fifo.png" --no-validation >"$S/19b.out" 2>"$S/19b.err"; rc=$?; t=$(($(now_ms) - t0))
    [ "$rc" = 2 ] && [ -p "$S/19.fifo.png" ] || bad=1
    obs="$obs; FIFO: exit $rc in ${t} ms, still a FIFO: $([ -p "$S/19.fifo.png" ] && echo yes || echo NO)"
    printf 'keep me\n' >"$S/19.target.png"; ln -s "$S/19.target.png" "$S/19.link.png"
    timeout 20 "$V" render "$BOX" --out "$S/19.link.png" --no-validation >"$S/19c.out" 2>"$S/19c.err"; rc=$?
    [ "$rc" = 2 ] && [ "$(cat "$S/19.target.png")" = "keep me" ] && [ -L "$S/19.link.png" ] || bad=1
    obs="$obs; symlink to a file: exit $rc, target $([ "$(cat "$S/19.target.png")" = "keep me" ] && echo untouched || echo OVERWRITTEN)"
    ln -s "$S/19.nowhere.png" "$S/19.dangling.png"
    timeout 20 "$V" render "$BOX" --out "$S/19.dangling.png" --no-validation >"$S/19d.out" 2>"$S/19d.err"; rc=$?
    [ "$rc" = 2 ] && [ ! -e "$S/19.nowhere.png" ] || bad=1
    obs="$obs; dangling symlink: exit $rc, target $([ -e "$S/19.nowhere.png" ] && echo CREATED || echo 'not created')"
    judge 19 $bad "$obs; \"$(line1 "$S/19a.err" 90)\""
}

# ---------------------------------------------------------------- 20
a20() {
    # /tmp/attack-sh/g20/b: four levels deep, so ../../../../ is /
    local g=$S/g20/b bad=0 obs="" v rc rca uri
    mkdir -p "$g"; cp "$ROOT"/fixtures/box/glTF/* "$g/"
    cp "$ROOT/fixtures/box/glTF/BoxTextured0.bin" "$S/outside20.bin"
    ln -s /etc/passwd "$g/evil.bin"
    # name|uri|must-render-with-flag
    for v in 'dotdot|../../../../etc/passwd|' 'fileuri|file:///etc/passwd|' 'absolute|/etc/passwd|' \
             'percent|%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd|' 'symlink|evil.bin|' 'valid-outside|../../outside20.bin|yes'; do
        IFS='|' read -r name uri must <<<"$v"
        sed "s#\"BoxTextured0.bin\"#\"$uri\"#" "$g/BoxTextured.gltf" >"$g/$name.gltf"
        "$V" render --mesh "$g/$name.gltf" --out "$S/20.png" --no-validation >"$S/20.$name.out" 2>"$S/20.$name.err"; rc=$?
        "$V" render --mesh "$g/$name.gltf" --out "$S/20.png" --no-validation --allow-outside-paths >"$S/20.$name.aout" 2>"$S/20.$name.aerr"; rca=$?
        local named=no tried=yes
        grep -qF -- "$uri" "$S/20.$name.err" && named=yes
        grep -q 'allow-outside-paths lifts this\|file: URIs are refused' "$S/20.$name.aerr" && tried=no
        [ "$rc" = 2 ] && [ $named = yes ] && [ $tried = yes ] || bad=1
        [ -z "$must" ] || [ "$rca" = 0 ] || bad=1
        obs="$obs; $name: exit $rc naming it: $named, with the flag exit $rca$( [ $tried = yes ] && echo ' (tried' || echo ' (STILL REFUSED')$( [ "$rca" = 0 ] && echo ', rendered)' || echo ": $(line1 "$S/20.$name.aerr" 300 | sed 's#^.*\.gltf: ##' | cut -c1-45))")"
    done
    judge 20 $bad "${obs#; }; e.g. \"$(line1 "$S/20.dotdot.err" 170 | sed "s#$S/##")\""
}

# ---------------------------------------------------------------- 21
a21() {
    local d=$S/o21/a bad=0 obs="" rc name
    mkdir -p "$d"
    printf 'mtllib /etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$d/abs.obj"
    printf 'mtllib ../../../../etc/passwd\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$d/dotdot.obj"
    printf 'newmtl m\nKd 1 0 0\nmap_Kd /etc/passwd\n' >"$d/ok.mtl"
    printf 'mtllib ok.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n' >"$d/mapkd.obj"
    for name in abs dotdot mapkd; do
        "$V" render --mesh "$d/$name.obj" --out "$S/21.png" --no-validation >"$S/21.$name.out" 2>"$S/21.$name.err"; rc=$?
        [ "$rc" = 2 ] && grep -q 'etc/passwd' "$S/21.$name.err" || bad=1
        obs="$obs; $name: exit $rc"
    done
    judge 21 $bad "${obs#; } (mtllib /etc/passwd, mtllib ../../../../etc/passwd, map_Kd /etc/passwd); \"$(line1 "$S/21.abs.err" 170 | sed "s#$S/##")\""
}

# ---------------------------------------------------------------- 22
craft() { # DIR SUITE [REFERENCES] [FIXTURE-NAME]
    python3 - "$@" <<'EOF'
import json, sys
d, suite = sys.argv[1], sys.argv[2]
refs = sys.argv[3] if len(sys.argv) > 3 and sys.argv[3] else None
fx = sys.argv[4] if len(sys.argv) > 4 else None
def head(h):
    h['suite'] = suite
    if refs: h['references'] = refs
    if fx: h['filters'] = []
def case(c):
    if fx:
        c['name'] = c['name'].replace('box/', fx + '/', 1); c['key']['fixture'] = fx
j = json.load(open(d + '/results.json'))
head(j['header']); [case(c) for c in j['cases']]
json.dump(j, open(d + '/results.json', 'w'))
out = []
for l in open(d + '/results.jsonl').read().splitlines():
    o = json.loads(l)
    if 'header' in o: head(o['header'])
    if 'case' in o: case(o['case'])
    out.append(json.dumps(o, separators=(',', ':')))
open(d + '/results.jsonl', 'w').write('\n'.join(out) + '\n')
EOF
}
a22() {
    local co=$S/co22 evil=$S/evil22 before bad=0 ra rb rc fx
    mkdir -p "$co" "$evil"
    cp -a "$ROOT/fixtures" "$ROOT/reference-images" "$co/"; cp -a "$ROOT/fixtures" "$ROOT/reference-images" "$evil/"
    drop_ref "$co/reference-images"; drop_ref "$evil/reference-images"
    (cd "$co" && "$V" run "${ONE[@]}" --out "$co/run" >"$S/22run.out" 2>&1)
    cp -a "$co/run" "$co/run-a"; cp -a "$co/run" "$co/run-b"; cp -a "$co/run" "$co/run-c"
    craft "$co/run-a" "$evil/fixtures/default.toml"
    craft "$co/run-b" "$evil/fixtures/default.toml" "$evil/reference-images"
    fx="../../$(basename "$evil")/reference-images/box"
    mkdir -p "$co/$(basename "$evil")/reference-images/box/front/256x256"
    cp "$co/run/actual/box/front/256x256/msaa-1.png" "$co/$(basename "$evil")/reference-images/box/front/256x256/"
    craft "$co/run-c" "$evil/fixtures/default.toml" "" "$fx"
    before=$(tree_sum "$evil")
    (cd "$co" && "$V" bless run-a >"$S/22a.out" 2>"$S/22a.err"); ra=$?
    (cd "$co" && "$V" bless run-b >"$S/22b.out" 2>"$S/22b.err"); rb=$?
    (cd "$co" && "$V" bless run-c --allow-partial >"$S/22c.out" 2>"$S/22c.err"); rc=$?
    [ "$(tree_sum "$evil")" = "$before" ] && w="untouched" || { w="WRITTEN"; bad=1; }
    [ "$rb" = 2 ] || bad=1
    judge 22 $bad "header.suite -> $(basename "$evil")/fixtures/default.toml (a byte-identical copy, same digest): bless exit $ra, wrote into the run's own references ($(line1 "$S/22a.out" 60 | sed "s#$S/##")); + header.references -> $(basename "$evil"): exit $rb \"$(line1 "$S/22b.err" 160 | sed "s#$S/##g")\"; + case fixture '$fx': exit $rc \"$(line1 "$S/22c.out" 100 | sed "s#$S/##g")\"; $(basename "$evil")/ $w (sha256 + listing)"
}

# ---------------------------------------------------------------- 23
a23() {
    local e=$S/e23 rcs rcf vs vf bad=0
    mkdir -p "$e/s/lavapipe" "$e/f/lavapipe"
    printf '\xef\xbb\xbf%s\n' "$BOX" >"$e/s/lavapipe/skips.txt"
    printf '\xef\xbb\xbf%s,fail\n' "$BOX" >"$e/f/lavapipe/fails.csv"
    "$V" run "${ONE[@]}" --expectations "$e/s" --out "$S/r23s" >"$S/23s.out" 2>&1; rcs=$?
    vs=$(json "$S/r23s/results.json" "d['cases'][0]['outcome']+'/'+d['cases'][0]['verdict']")
    copy_refs "$S/refs23"; drop_ref "$S/refs23"
    "$V" run "${ONE[@]}" --expectations "$e/f" --references "$S/refs23" --out "$S/r23f" >"$S/23f.out" 2>&1; rcf=$?
    vf=$(json "$S/r23f/results.json" "d['cases'][0]['outcome']+'/'+d['cases'][0]['verdict']")
    [ "$rcs" = 0 ] && [ "$vs" = skip/skip ] && [ "$rcf" = 0 ] && [ "$vf" = fail/expected-fail ] || bad=1
    judge 23 $bad "skips.txt with a BOM on its only line: exit $rcs, case $vs; fails.csv with a BOM on its only line (failing case): exit $rcf, case $vf"
}

# ---------------------------------------------------------------- 24, 25
aexp() { # ID KIND
    local id=$1 e=$S/e$1 rc t0 t bad=0 obs="" f
    for f in fails.csv flakes.txt skips.txt; do
        rm -rf "$e"; mkdir -p "$e/lavapipe"
        if [ "$2" = fifo ]; then mkfifo "$e/lavapipe/$f"; else ln -s /dev/zero "$e/lavapipe/$f"; fi
        t0=$(now_ms)
        timeout 20 "$V" run "${ONE[@]}" --expectations "$e" --out "$S/r$id.$f" >"$S/$id.$f.out" 2>"$S/$id.$f.err"; rc=$?
        t=$(($(now_ms) - t0))
        [ "$rc" = 2 ] && [ "$t" -lt 5000 ] || bad=1
        obs="$obs; $f: exit $rc in ${t} ms"
    done
    judge "$id" $bad "${obs#; }; \"$(grep -h . "$S/$id.fails.csv.err" | tail -n1 | sed "s#$S/##" | cut -c1-100)\""
}

# ---------------------------------------------------------------- 26, 26b
a26() {
    local refs=$S/refs26 rc t0 t bad=0 oc
    copy_refs "$refs"
    rm "$refs/box/front/256x256/msaa-1.png"; mkfifo "$refs/box/front/256x256/msaa-1.png"
    t0=$(now_ms)
    timeout -k 2 30 "$V" run "${ONE[@]}" --no-isolation --references "$refs" --out "$S/r26" >"$S/26.out" 2>&1; rc=$?
    t=$(($(now_ms) - t0))
    oc=$(json "$S/r26/results.json" "d['cases'][0]['outcome']+': '+d['cases'][0]['message']" | sed "s#$S/##g")
    [ "$rc" = 1 ] && [ "$t" -lt 10000 ] && case $oc in fail:*) true ;; *) false ;; esac || bad=1
    judge 26 $bad "reference PNG a FIFO, --no-isolation: exit $rc in ${t} ms, case ${oc:-not recorded}"
}
a26b() {
    local refs=$S/refs26b rc t0 t bad=0 obs="" f p wch iso
    for f in msaa-1.png.json msaa-1.envelope.json; do
        copy_refs "$refs"
        rm "$refs/box/front/256x256/$f"; mkfifo "$refs/box/front/256x256/$f"
        t0=$(now_ms)
        (exec timeout -k 5 10 "$V" run "${ONE[@]}" --no-isolation --references "$refs" --out "$S/r26b.$f" >"$S/26b.$f.out" 2>&1) &
        p=$!; STARTED+=("$p")
        sleep 4
        wch=$(for c in $(cat /proc/"$p"/task/*/children 2>/dev/null); do cat /proc/"$c"/task/*/wchan 2>/dev/null | tr '\0' '\n'; echo; done | grep -o 'wait_for_partner' | head -n1)
        wait "$p" 2>/dev/null; rc=$?
        t=$(($(now_ms) - t0))
        [ "$t" -lt 10000 ] || bad=1
        obs="$obs; $f a FIFO: $( [ "$t" -ge 10000 ] && echo "still running at 10 s (a thread blocked in ${wch:-?}, opening the FIFO); timeout(1)'s SIGTERM at 10 s $( [ "$rc" = 137 ] && echo 'did not end it within 5 s, SIGKILL at 15 s did' || echo "ended it (exit $rc)")" || echo "ended in ${t} ms, exit $rc")"
    done
    # The same sidecar FIFO with worker isolation: bounded by the case timeout.
    copy_refs "$refs"; rm "$refs/box/front/256x256/msaa-1.png.json"; mkfifo "$refs/box/front/256x256/msaa-1.png.json"
    t0=$(now_ms)
    timeout -k 2 30 "$V" run "${ONE[@]}" --timeout 2s --references "$refs" --out "$S/r26b.iso" >"$S/26b.iso.out" 2>&1; rc=$?
    t=$(($(now_ms) - t0))
    iso=$(json "$S/r26b.iso/results.json" "d['cases'][0]['outcome']")
    obs="$obs; isolated with --timeout 2s: exit $rc in ${t} ms, case ${iso:-?} (not the fail \"not a regular file\" that a PNG FIFO gets)"
    # bless into a references folder whose sidecar is a FIFO
    "$V" run "${ONE[@]}" --out "$S/r26b.bless" >/dev/null 2>&1
    t0=$(now_ms)
    timeout -k 2 8 "$V" bless "$S/r26b.bless" --references "$refs" --dry-run >"$S/26b.bless.out" 2>&1; rc=$?
    t=$(($(now_ms) - t0))
    [ "$t" -lt 8000 ] || bad=1
    obs="$obs; bless --dry-run --references (that folder): $( [ "$t" -ge 8000 ] && echo "still running at 8 s, ended by timeout(1) (exit $rc)" || echo "exit $rc in ${t} ms")"
    judge 26b $bad "--no-isolation, reference's files replaced by a FIFO: ${obs#; }"
}

# ---------------------------------------------------------------- 27
a27() {
    local d=$S/m27 rc bad=0 nl parse
    mkdir -p "$d"; mount -t tmpfs -o size=200k tmpfs "$d" && MOUNTS+=("$d")
    "$V" run box/front/256x256 --no-validation --out "$d/run" >"$S/27.out" 2>"$S/27.err"; rc=$?
    nl=$(tail -c 1 "$d/run/results.jsonl" 2>/dev/null | od -An -c | tr -d ' ')
    parse=$(python3 -c "
import json,sys
t=open(sys.argv[1]).read(); ls=t.split('\n')
assert ls[-1]=='', 'no final newline'
for i,l in enumerate(ls[:-1]): json.loads(l)
print('all %d lines parse' % (len(ls)-1))" "$d/run/results.jsonl" 2>&1 | tail -n1)
    [ "$rc" = 2 ] && grep -q 'No space left on device' "$S/27.err" && [ "$nl" = '\n' ] && case $parse in all*) true ;; *) false ;; esac || bad=1
    judge 27 $bad "200k tmpfs: exit $rc, \"$(grepline 'No space' "$S/27.err" 150 | sed "s#$S/##g")\"; results.jsonl ends with newline: $([ "$nl" = '\n' ] && echo yes || echo "no ($nl)"), $parse"
}

# ---------------------------------------------------------------- 28
a28() {
    local d=$S/m28 rc1 rc2 rc3 bad=0
    mkdir -p "$d" "$S/m28b"
    mount -t tmpfs -o ro,size=1m tmpfs "$d" && MOUNTS+=("$d")
    "$V" run "${ONE[@]}" --out "$d" >"$S/28a.out" 2>"$S/28a.err"; rc1=$?
    "$V" run "${ONE[@]}" --out "$d/run" >"$S/28b.out" 2>"$S/28b.err"; rc2=$?
    mount -t tmpfs -o size=1m tmpfs "$S/m28b" && MOUNTS+=("$S/m28b")
    "$V" run "${ONE[@]}" --out "$S/m28b/run" >/dev/null 2>&1
    mount -o remount,ro "$S/m28b"
    "$V" run "${ONE[@]}" --out "$S/m28b/run" --force >"$S/28c.out" 2>"$S/28c.err"; rc3=$?
    for f in a b c; do grep -q 'Read-only file system' "$S/28$f.err" || bad=1; grep -qi 'remov' "$S/28$f.err" "$S/28$f.out" && bad=1; done
    [ "$rc1" = 2 ] && [ "$rc2" = 2 ] && [ "$rc3" = 2 ] || bad=1
    judge 28 $bad "read-only mount as --out: exit $rc1 \"$(grepline 'Read-only' "$S/28a.err" 100 | sed "s#$S/##")\"; a folder inside it: exit $rc2 \"$(grepline 'Read-only' "$S/28b.err" 100 | sed "s#$S/##")\"; an earlier run folder remounted read-only, --force: exit $rc3 \"$(grepline 'Read-only' "$S/28c.err" 100 | sed "s#$S/##")\"; no message about removing"
}

a1; a2; a3; a3b; a4; a4b; a56; a78
asig 9 TERM 143; asig 10 HUP 129; a11; a12; a13; a14; a15; a16; a17; a18; a19; a20; a21; a22; a23
aexp 24 fifo; aexp 25 devzero; a26; a26b; a27; a28
echo "$OK of $TOT handled"
