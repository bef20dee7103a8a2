#!/usr/bin/env bash
# Runs every domain/problem pair under DIR with souschef's searches and, when they are
# installed, Fast Downward (lama-first, astar(lmcut())) and pyperplan (gbf, hff); checks
# every plan with `souschef pddl validate` and prints per-domain coverage, median wall
# time and plan-cost sums side by side. One problem at a time.
#
#   bench/planner.sh DIR [--time-limit S] [--planners a,b@S,...] [--domains a,b,...] [--out FILE]
#
# A planner listed as NAME@S runs with a time limit of S seconds instead of --time-limit,
# e.g. an anytime search at a shorter limit than the planner it is compared with.
set -euo pipefail
if [[ $# -lt 1 ]]; then
    echo "usage: bench/planner.sh DIR [--time-limit S] [--planners LIST] [--domains LIST] [--out FILE]" >&2
    exit 2
fi
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --quiet --bin souschef
target="${CARGO_TARGET_DIR:-$root/target}"
# Run a private copy, so that a rebuild during the run cannot swap the binary.
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$target/release/souschef" "$work/souschef"
python3 "$root/bench/planner.py" --souschef "$work/souschef" "$@"
