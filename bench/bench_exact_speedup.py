"""Is a simulator speed-up exact, and how much faster is it? Drives the same suite routes with
this checkout's code and with the code of a git revision, alternately in fresh processes, and
compares the route logs bit for bit.

    python bench/bench_exact_speedup.py --against c312bea~1                # the expert, 6 routes
    python bench/bench_exact_speedup.py --against c312bea~1 \\
        --checkpoint results/runs/tfpp_single/seed_1/checkpoints/final.pt --routes 10

Prints each side's median wall time over ``--repeats`` runs, their ratio, and whether every
route log (events, trace, scores; not the wall time) is identical. One process per run, one
torch thread, one core at a time: run it on an otherwise idle machine.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def drive(ckpt: str | None, ids: list[int], out: str) -> None:
    """(In a child process) drive routes ``ids`` of the bench-seed suite; write logs and time."""
    import time
    import drif  # noqa: F401  (before torch: MKL's pin and the allocator setting)
    import torch
    torch.set_num_threads(1)
    from drif import scoring
    from drif.evaluate import run_route
    from drif.sim.routes import make_suite
    if ckpt:
        from drif.agents.drif_agent import AgentFromCheckpoint
        make_agent = AgentFromCheckpoint(ckpt)
    else:
        from drif.agents.expert import Expert as make_agent
    suite = make_suite(2024, 220)
    run_route(suite[ids[0]], make_agent)                  # warm-up: imports, first-call costs
    logs, t = [], time.perf_counter()
    for k in ids:
        log = run_route(suite[k], make_agent)
        log.pop("duration_system", None)
        logs.append(log)
    wall = time.perf_counter() - t
    with open(out, "w") as f:
        json.dump({"wall": wall, "logs": scoring._json_safe(logs)}, f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--against", required=True, help="git revision to compare with (e.g. HEAD~1)")
    ap.add_argument("--checkpoint", help="a stage-2 final.pt to drive; default: the expert")
    ap.add_argument("--routes", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--drive", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.drive:
        ck, ids, out = a.drive
        return drive(ck if ck != "-" else None, [int(x) for x in ids.split(",")], out)
    # the parent only: a child imports drif from its side's src (PYTHONPATH), and inherits the
    # numpy pin this import puts in os.environ, whichever revision it runs
    sys.path.insert(0, os.path.join(ROOT, "src"))
    import drif  # noqa: F401
    tmp = tempfile.mkdtemp(prefix="drif_bench_")
    old = os.path.join(tmp, "old")
    subprocess.run(["git", "worktree", "add", "--detach", "-f", old, a.against], cwd=ROOT, check=True,
                   capture_output=True)
    try:
        step = max(1, 220 // a.routes)
        ids = ",".join(str(k) for k in range(0, 220, step)[: a.routes])
        ck = os.path.abspath(a.checkpoint) if a.checkpoint else "-"
        walls, logs = {"new": [], "old": []}, {}
        for r in range(a.repeats):
            for side, src in (("old", os.path.join(old, "src")), ("new", os.path.join(ROOT, "src"))):
                out = os.path.join(tmp, f"{side}_{r}.json")
                env = dict(os.environ, PYTHONPATH=src)
                subprocess.run([sys.executable, os.path.abspath(__file__), "--against", a.against,
                                "--drive", ck, ids, out], env=env, check=True)
                with open(out) as f:
                    res = json.load(f)
                walls[side].append(res["wall"])
                logs.setdefault(side, res["logs"])
                if res["logs"] != logs[side]:
                    print(f"warning: {side} run {r} differs from its own first run")
        same = logs["old"] == logs["new"]
        mo, mn = statistics.median(walls["old"]), statistics.median(walls["new"])
        agent = os.path.relpath(a.checkpoint) if a.checkpoint else "expert"
        print(f"{agent}, routes {ids} of the bench-seed suite, {a.repeats} repeats each, alternating")
        print(f"  {a.against}: median {mo:.1f} s  ({', '.join(f'{w:.1f}' for w in walls['old'])})")
        print(f"  this checkout: median {mn:.1f} s  ({', '.join(f'{w:.1f}' for w in walls['new'])})")
        print(f"  ratio new/old {mn / mo:.2f}; route logs identical: {same}")
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", old], cwd=ROOT, capture_output=True)


if __name__ == "__main__":
    main()
