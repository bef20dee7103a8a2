#!/usr/bin/env python3
"""The paper's recognition table on held-out looks: mean |detected - true| change time
per state, for 1 vs 3 training timelines and the content vs the entire gazing area, for
each encoder (the builtin one and the plain colour-statistics baseline).

    souschef sim dataset --out DATA --per-state 4 --fps 5 --randomize-looks --held-out-looks 4
    bench/other_renderer.py --out OTHER --per-state 4 --seed 101     (optional)
    bench/recognition_table.py --data DATA [--other OTHER] [--souschef target/release/souschef]

Probes train on DATA's timelines 1-3 (each alone for the 1-timeline rows, averaged over
the three) and are evaluated on DATA/held-out/ (looks no training timeline has) and,
with --other, on the independent renderer's timelines, which nothing is ever tuned on.
A change never declared counts as the time from the truth to the timeline's end.

    bench/other_renderer.py --out CAM --per-state 6 --seed 410 --camera 41   (per camera)
    bench/recognition_table.py --within CAM [CAM ...]

trains, within each camera, on its timelines 1-3 and evaluates on the rest, and pools
the errors of all cameras per row ("declared early" counts false alarms).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

STATES = (
    ("butter", "butter-melting", "melted-butter"),
    ("water", "water-boiling", "boiled-water"),
    ("egg", "egg-cooking", "cooked-egg"),
)


def run(cmd):
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{res.stderr}")
    return res.stdout


def other_timelines(other):
    rows = []
    with open(os.path.join(other, "index.tsv")) as f:
        next(f)
        for line in f:
            state, name, change, content, entire = line.rstrip("\n").split("\t")[:5]
            d = os.path.join(other, name)
            end = max(float(n[: -len(".jpg")]) for n in os.listdir(d) if n.endswith(".jpg"))
            rows.append((state, d, float(change), {"content": content, "entire": entire}, end))
    return rows


def errors(bin_, probe, recordings, gaze=None, ends=None, signed=False):
    """|difference| (or, with `signed`, declared - true) per recording; a miss costs the
    time to the recording's end."""
    out = []
    for i, rec in enumerate(recordings):
        cmd = [bin_, "eval", "recognize", "--probe", probe, "--json", rec]
        if gaze:
            cmd[3:3] = ["--gaze", gaze[i]]
        for row in json.loads(run(cmd)):
            if row["difference_s"] is None:
                end = ends[i] if ends else 2 * row["annotation_s"]
                out.append(abs(end - row["annotation_s"]))
            else:
                d = row["difference_s"]
                out.append(d if signed else abs(d))
    return out


def within(bin_, args):
    """The issue's protocol on foreign cameras: within each suite (one camera), train on
    1 or 3 of its timelines and evaluate on the others; the errors of every suite are
    pooled per row."""
    suites = [other_timelines(d) for d in args.within]
    work = tempfile.mkdtemp(prefix="recognition-within-")
    print("| state | encoder | gazing area | training timelines | evaluations | mean abs difference (s) | max (s) | declared early |")
    print("|---|---|---|---|---|---|---|---|")
    for short, _, label in STATES:
        if short not in args.states.split(","):
            continue
        for encoder in args.encoders.split(","):
            for crop in ("content", "entire"):
                for n in (1, 3):
                    err, early = [], 0
                    for s, rows in enumerate(suites):
                        mine = [r for r in rows if r[0] == short]
                        if len(mine) < 4:
                            continue
                        train, test = mine[:3], mine[3:]
                        gaze = mine[0][3][crop]
                        sets = [[t] for t in train] if n == 1 else [train]
                        for k, recs in enumerate(sets):
                            probe = os.path.join(work, f"{short}-{encoder}-{crop}-{n}-{s}-{k}.json")
                            run([bin_, "train", "--state", label, "--encoder", encoder, "--crop", crop,
                                 "--gaze", gaze, "--recordings", *[f"{d}@{c}" for _, d, c, _, _ in recs],
                                 "--out", probe, *args.train_arg])
                            signed = errors(bin_, probe, [f"{d}@{c}" for _, d, c, _, _ in test],
                                            gaze=[gaze] * len(test), ends=[e for *_, e in test],
                                            signed=True)
                            if args.detail:
                                names = " ".join(f"{os.path.basename(d)} {e:+.1f}" for (_, d, *_), e in zip(test, signed))
                                print(f"{short} {encoder} {crop} {n} {args.within[s]} trained on "
                                      f"{','.join(os.path.basename(d) for _, d, *_ in recs)}: {names}",
                                      file=sys.stderr)
                            early += sum(1 for e in signed if e < 0)
                            err += [abs(e) for e in signed]
                    if err:
                        print(f"| {short} | {encoder} | {crop} | {n} | {len(err)} | {sum(err) / len(err):.2f} "
                              f"| {max(err):.2f} | {early} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", help="a sim dataset with held-out looks")
    ap.add_argument("--other")
    ap.add_argument("--within", nargs="+", metavar="DIR",
                    help="other_renderer.py --camera suites: in each, train on timelines 1-3 and evaluate on the rest")
    ap.add_argument("--souschef", default="target/release/souschef")
    ap.add_argument("--encoders", default="builtin,colour-stats")
    ap.add_argument("--states", default="butter,water,egg")
    ap.add_argument("--train-arg", action="append", default=[],
                    help="an extra argument for `souschef train` (repeat), e.g. --train-arg=--lookback=0")
    ap.add_argument("--detail", action="store_true",
                    help="with --within, print each evaluation's signed error to stderr")
    args = ap.parse_args()
    bin_ = os.path.abspath(args.souschef)
    if args.within:
        return within(bin_, args)
    other = other_timelines(args.other) if args.other else []
    work = tempfile.mkdtemp(prefix="recognition-table-")
    table = []
    for short, sim, label in STATES:
        if short not in args.states.split(","):
            continue
        train = [os.path.join(args.data, f"{sim}-{i}.mcap") for i in (1, 2, 3)]
        held = sorted(
            os.path.join(args.data, "held-out", n)
            for n in os.listdir(os.path.join(args.data, "held-out"))
            if n.startswith(sim) and n.endswith(".mcap")
        )
        mine = [o for o in other if o[0] == short]
        for encoder in args.encoders.split(","):
            for crop in ("content", "entire"):
                for n in (1, 3):
                    sets = [[t] for t in train] if n == 1 else [train]
                    held_err, other_err, rules = [], [], []
                    for k, recs in enumerate(sets):
                        probe = os.path.join(work, f"{short}-{encoder}-{crop}-{n}-{k}.json")
                        run([bin_, "train", "--state", label, "--encoder", encoder, "--crop", crop,
                             "--recordings", *recs, "--out", probe, *args.train_arg])
                        with open(probe) as f:
                            rules.append(json.load(f)["detector"])
                        held_err += errors(bin_, probe, held)
                        if mine:
                            other_err += errors(
                                bin_, probe, [f"{d}@{c}" for _, d, c, _, _ in mine],
                                gaze=[g[crop] for _, _, _, g, _ in mine],
                                ends=[e for *_, e in mine],
                            )
                    mean = lambda v: sum(v) / len(v) if v else float("nan")
                    row = (short, encoder, crop, n, mean(held_err), max(held_err), mean(other_err),
                           max(other_err) if other_err else float("nan"), rules[-1])
                    table.append(row)
                    print("%-6s %-12s %-7s %d  held-out looks %6.2f s (max %6.2f)  other renderer %6.2f s (max %6.2f)  rule %s"
                          % (row[:8] + (json.dumps(row[8]),)), flush=True)
    print()
    print("| state | encoder | gazing area | training timelines | held-out looks (s) | other renderer (s) |")
    print("|---|---|---|---|---|---|")
    for r in table:
        print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]:.2f} | {r[6]:.2f} |")


if __name__ == "__main__":
    main()
