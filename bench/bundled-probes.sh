#!/usr/bin/env bash
# Regenerates the bundled sessions' probes exactly: records twelve simulated timelines
# per visual state with fixed seeds (`souschef sim record`), trains a probe on them
# with the builtin encoder and the session's gazing areas (`souschef train --session`),
# and writes it into each session that names the state in its [probes]. Seeds 11-22
# train; tests evaluate the probes on other seeds. Twelve, not the paper's few: with six,
# the butter probe landed up to 4 s off on seeds 1-10; with twelve, within 0.9 s.
#
#   bench/bundled-probes.sh [--check]    (--check: fail if a committed probe differs)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
check=0
if [[ "${1:-}" == "--check" ]]; then check=1; fi
cargo build --release --quiet --bin souschef
target="${CARGO_TARGET_DIR:-$root/target}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$target/release/souschef" "$work/souschef"
export SOUSCHEF_CACHE_DIR="$work/cache"

# state label  sim state       ingredient  sessions (session:probe file)
probes=(
    "melted-butter butter-melting butter butter-sunny-side-up:probes/melted-butter.json sauteed-broccoli:probes/melted-butter.json"
    "cooked-egg egg-cooking egg butter-sunny-side-up:probes/cooked-egg.json"
    "boiled-water water-boiling water sauteed-broccoli:probes/boiled-water.json"
)
status=0
for entry in "${probes[@]}"; do
    read -r label sim ingredient targets <<<"$entry"
    recordings=()
    for seed in $(seq 11 22); do
        name="$sim-seed$seed.mcap"
        (cd "$work" && ./souschef sim record --state "$sim" --seed "$seed" --fps 10 --out "$name" >/dev/null)
        recordings+=("$name")
    done
    for target_entry in $targets; do
        session="${target_entry%%:*}"
        file="${target_entry#*:}"
        out="$work/$session-$label.json"
        # --lookback 0: these probes read how the food looks alone. On seeds 1-10 and
        # 97, a butter probe that also reads the change over 10 s declared one melt
        # 22.7 s early (mean 2.68 s, against 0.49 s); egg and water were even.
        (cd "$work" && ./souschef train --session "$root/sessions/$session" --state "$label" \
            --ingredient "$ingredient" --lookback 0 --recordings "${recordings[@]}" --out "$out" >/dev/null)
        dest="sessions/$session/$file"
        if [[ $check == 1 ]]; then
            if cmp -s "$out" "$dest"; then
                echo "$dest: up to date"
            else
                echo "$dest: differs from a fresh training" >&2
                status=1
            fi
        else
            cp "$out" "$dest"
            echo "wrote $dest"
        fi
    done
done
exit $status
