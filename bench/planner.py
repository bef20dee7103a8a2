"""Side-by-side planner benchmark; see planner.sh for usage."""

import argparse
import importlib.util
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SOUSCHEF_SEARCHES = ["astar-lmcut", "astar-hmax", "gbfs-ff", "lazy-ff", "anytime-ff", "anytime-lama"]


def fast_downward_driver():
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        return None
    driver = Path(spec.submodule_search_locations[0]) / "downward" / "fast-downward.py"
    return driver if driver.is_file() else None


def has_pyperplan():
    return importlib.util.find_spec("pyperplan") is not None


def planners(souschef, wanted):
    """Planner name -> function(domain, problem, workdir, limit) -> (argv, plan path)."""
    table = {}
    for search in SOUSCHEF_SEARCHES:
        def run(domain, problem, work, limit, search=search):
            plan = work / "plan"
            argv = [souschef, "pddl", "solve", str(domain), str(problem), "--search", search,
                    "--time-limit", str(limit), "--plan-file", str(plan)]
            return argv, plan
        table["souschef-" + search] = run
    driver = fast_downward_driver()
    if driver:
        def fd(config):
            def run(domain, problem, work, limit):
                argv = [sys.executable, str(driver), "--overall-time-limit", f"{limit:g}s"]
                if config[0] == "--alias":
                    argv += config + [str(domain), str(problem)]
                else:
                    argv += [str(domain), str(problem)] + config
                return argv, work / "sas_plan"
            return run
        table["fd-lama-first"] = fd(["--alias", "lama-first"])
        table["fd-astar-lmcut"] = fd(["--search", "astar(lmcut())"])
    if has_pyperplan():
        def pyperplan(domain, problem, work, limit):
            # pyperplan writes PROBLEM.soln next to the problem: use a copy.
            local = work / problem.name
            shutil.copy(problem, local)
            argv = [sys.executable, "-m", "pyperplan", "-s", "gbf", "-H", "hff", str(domain), str(local)]
            return argv, work / (problem.name + ".soln")
        table["pyperplan-gbf-hff"] = pyperplan
    if wanted:
        missing = [w for w in wanted if w not in table]
        if missing:
            sys.exit(f"unknown or unavailable planners: {', '.join(missing)} (available: {', '.join(table)})")
        table = {k: table[k] for k in wanted}
    return table


def pairs(root, domains):
    for domain in sorted(root.rglob("domain.pddl")):
        name = str(domain.parent.relative_to(root)) or domain.parent.name
        if domains and name not in domains:
            continue
        for problem in sorted(domain.parent.glob("*.pddl")):
            if not problem.name.startswith("domain"):
                yield name, domain, problem


def validate(souschef, domain, problem, plan):
    out = subprocess.run([souschef, "pddl", "validate", str(domain), str(problem), str(plan)],
                         capture_output=True, text=True)
    words = out.stdout.split()
    if out.returncode == 0 and len(words) >= 3 and words[0] == "valid,":
        return int(words[2])
    return None


def run_one(souschef, planner, domain, problem, limit):
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        argv, plan = planner(domain, problem, work, limit)
        env = dict(os.environ, PYTHONHASHSEED="0")
        start = time.monotonic()
        # A session of its own, so that a timeout kills the planner's children too.
        proc = subprocess.Popen(argv, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env, start_new_session=True)
        try:
            code = proc.wait(timeout=limit + 2)
            wall = time.monotonic() - start
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return {"status": "timeout", "wall": limit}
        if not plan.is_file():
            status = "timeout" if wall >= limit else ("unsolvable" if code in (1, 11, 12) else "noplan")
            if code == 34:
                status = "unsupported"
            return {"status": status, "wall": wall}
        cost = validate(souschef, domain, problem, plan)
        if cost is None:
            return {"status": "invalid", "wall": wall}
        return {"status": "ok", "wall": wall, "cost": cost}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir", type=Path)
    parser.add_argument("--souschef", required=True)
    parser.add_argument("--time-limit", type=float, default=60)
    parser.add_argument("--planners", default="")
    parser.add_argument("--domains", default="")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    # NAME@S runs planner NAME with a time limit of its own, S seconds.
    limits = {}
    for entry in (p for p in args.planners.split(",") if p):
        name, _, seconds = entry.partition("@")
        limits[name] = float(seconds) if seconds else args.time_limit
    domains = {d for d in args.domains.split(",") if d}
    table = planners(args.souschef, list(limits))
    labels = {name: name + (f"@{limits[name]:g}" if limits.get(name, args.time_limit) != args.time_limit
                            else "") for name in table}
    results = {}
    out = open(args.out, "a") if args.out else None
    for domain_name, domain, problem in pairs(args.dir, domains):
        for name, planner in table.items():
            limit = limits.get(name, args.time_limit)
            r = run_one(args.souschef, planner, domain, problem, limit)
            label = labels[name]
            r.update(planner=label, domain=domain_name, problem=problem.name, time_limit=limit)
            results.setdefault(domain_name, {}).setdefault(label, []).append(r)
            print(f"{domain_name}/{problem.name} {label}: {r['status']} {r['wall']:.2f}s"
                  + (f" cost {r['cost']}" if "cost" in r else ""), file=sys.stderr, flush=True)
            if out:
                out.write(json.dumps(r) + "\n")
                out.flush()
    report(results, list(labels.values()), args.time_limit)


def report(results, names, limit):
    print(f"\nTime limit {limit:g} s per problem unless a planner's name says @S, one problem at a time; cell = valid plans / problems "
          "(median wall s over them) [sum of plan costs].\n")
    print("| domain | n | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    totals = {n: [0, [], 0] for n in names}
    mismatches = []
    for domain in sorted(results):
        row = results[domain]
        n = len(next(iter(row.values())))
        cells = []
        for name in names:
            ok = [r for r in row[name] if r["status"] == "ok"]
            walls = [r["wall"] for r in ok]
            cost = sum(r["cost"] for r in ok)
            totals[name][0] += len(ok)
            totals[name][1] += walls
            totals[name][2] += cost
            median = f" ({statistics.median(walls):.2f}s)" if walls else ""
            cells.append(f"{len(ok)}/{n}{median} [{cost}]")
        print(f"| {domain} | {n} | " + " | ".join(cells) + " |")
        if "souschef-astar-lmcut" in row and "fd-astar-lmcut" in row:
            for ours, theirs in zip(row["souschef-astar-lmcut"], row["fd-astar-lmcut"]):
                if ours["status"] == theirs["status"] == "ok" and ours["cost"] != theirs["cost"]:
                    mismatches.append(f"{domain}/{ours['problem']}: {ours['cost']} vs {theirs['cost']}")
    n_all = sum(len(next(iter(r.values()))) for r in results.values())
    cells = []
    for name in names:
        solved, walls, cost = totals[name]
        median = f" ({statistics.median(walls):.2f}s)" if walls else ""
        cells.append(f"**{solved}/{n_all}**{median} [{cost}]")
    print(f"| **total** | {n_all} | " + " | ".join(cells) + " |")
    statuses = {}
    for row in results.values():
        for name in names:
            for r in row.get(name, []):
                statuses.setdefault(name, {}).setdefault(r["status"], 0)
                statuses[name][r["status"]] += 1
    print("\nOutcomes: " + "; ".join(f"{n}: " + ", ".join(f"{k} {v}" for k, v in sorted(s.items()))
                                    for n, s in statuses.items()))
    common_costs = {n: 0 for n in names}
    common = 0
    for domain, row in results.items():
        for runs in zip(*(row[n] for n in names)):
            if all(r["status"] == "ok" for r in runs):
                common += 1
                for n, r in zip(names, runs):
                    common_costs[n] += r["cost"]
    print(f"Sum of plan costs on the {common} problems every planner solved: "
          + ", ".join(f"{n} {c}" for n, c in common_costs.items()))
    if "souschef-astar-lmcut" in names and "fd-astar-lmcut" in names:
        print("Optimal cost mismatches (souschef-astar-lmcut vs fd-astar-lmcut): "
              + (", ".join(mismatches) if mismatches else "none"))


if __name__ == "__main__":
    main()
