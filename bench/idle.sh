#!/usr/bin/env bash
# The console left idle: converts and plans the bundled session headless, waits
# IDLE seconds with the simulated kitchen running SPEED times faster than real time,
# then approves the first action. Prints the peak resident memory before and after the
# wait and how long the first action took from its approval to done: both must stay
# flat however long the wait and however fast the kitchen.
#
#   bench/idle.sh [IDLE_SECONDS=600] [SPEED=20]
set -euo pipefail
idle="${1:-600}"
speed="${2:-20}"
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --quiet --bin souschef
target="${CARGO_TARGET_DIR:-$root/target}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$target/release/souschef" "$work/souschef"
session="$work/butter-sunny-side-up"
mkdir -p "$session"
cp -r sessions/butter-sunny-side-up/{recipe.md,session.toml,labels.toml,probes} "$session/"
rm -f "$session/functions.txt"

# Idle once before the kitchen starts (after planning) and once after its first
# action, so that both a kitchen not yet started and one running are measured.
cat >"$work/idle.script" <<EOF
convert
wait converted 30s
plan
wait planned 60s
pause ${idle}s
approve
wait action-done 120s
pause ${idle}s
approve
wait action-done 120s
force-quit
EOF

XDG_CONFIG_HOME="$work/config" "$work/souschef" run --headless --speed "$speed" \
    --session "$session" --script "$work/idle.script" >"$work/out.jsonl" &
pid=$!
peak_kb=0
samples="$work/rss"
: >"$samples"
while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || echo 0)
    echo "$(date +%s) ${rss:-0}" >>"$samples"
    sleep 1
done
wait "$pid"
python3 - "$work/out.jsonl" "$samples" "$idle" "$speed" <<'PY'
import json, sys
out, samples, idle, speed = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
waits = [json.loads(l) for l in open(out) if '"wait-ok"' in l]
done = [w["seconds"] for w in waits if w.get("condition") == "action-done"]
rss = [int(l.split()[1]) for l in open(samples) if l.split()[1].isdigit()]
print(f"idle {idle:.0f} s twice at speed {speed:g}")
print(f"first action, approval to done, after idling before the kitchen started: {done[0]:.2f} s")
print(f"second action, approval to done, after idling with the kitchen running: {done[1]:.2f} s")
if rss:
    third = max(1, len(rss) // 3)
    print(f"resident memory: {rss[0]/1024:.0f} MB at start, peak {max(rss)/1024:.0f} MB, "
          f"peak in the first third {max(rss[:third])/1024:.0f} MB, in the last third {max(rss[-third:])/1024:.0f} MB")
PY
