"""What drif's allocator setting (``drif.MALLOC``: glibc's mmap threshold 32 MiB, trim threshold
1 GiB) buys: the same workloads in fresh processes with it and with glibc's initial values
(``MALLOC_MMAP_THRESHOLD_=131072 MALLOC_TRIM_THRESHOLD_=131072``, which drif leaves as they are;
glibc would also raise its threshold as it goes, which the variables switch off), alternately.

    python bench/bench_malloc.py [--labels cache/labels/<id>] [--routes 6] [--repeats 2]

Workloads: the risk-label generator (bench/bench_risk.py, frames/s), a stage-2 training step
(bench/bench_train.py on a built label cache, samples/s; skipped without ``--labels``) and the
expert driving ``--routes`` suite routes on one core (s). Prints each figure's median, their
speed-up (drif's over glibc's, for rates and times alike), and the children's minor page faults,
system time and peak resident memory (medians; of the whole child, its start-up included). The
two settings alternate, in turn first. glibc's initial values also switch off its own raising of
the mmap threshold, so the speed-ups here bound the one against glibc's default from above;
README's Speed section has that comparison (against the code before drif's setting).
Allocation changes no arithmetic: the training step's checkpoints and the route logs are the
same either way (README, Speed, has the checks), so this bench times only.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
GLIBC_INITIAL = {"MALLOC_MMAP_THRESHOLD_": "131072", "MALLOC_TRIM_THRESHOLD_": "131072"}


def drive(n_routes: int) -> None:
    """(In a child) the expert on ``n_routes`` routes of the default suite, one core:
    bench_exact_speedup's driver, whose wall time it prints."""
    sys.path[:0] = [os.path.join(ROOT, "src"), os.path.join(ROOT, "bench")]
    import drif  # noqa: F401  (first: the pins and the allocator setting)
    from bench_exact_speedup import drive as drive_routes
    ids = list(range(0, 220, 220 // n_routes))[:n_routes]
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "drive.json")
        drive_routes(None, ids, out)
        with open(out) as f:
            print(f"drive: {json.load(f)['wall']:.2f} s")


def child(cmd: list[str], env: dict) -> tuple[str, int, float, float]:
    """Run ``cmd``; its stdout, minor page faults, system time and peak resident memory (GiB)."""
    p = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    out = p.stdout.read()
    _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}):\n{out}")
    return out, ru.ru_minflt, ru.ru_stime, ru.ru_maxrss / 2 ** 20


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--labels", help="a built label cache for the training step (skipped without)")
    ap.add_argument("--routes", type=int, default=6, help="suite routes the expert drives (1-220)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--drive", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.drive is not None:
        return drive(a.drive)
    if not 1 <= a.routes <= 220:
        ap.error(f"--routes {a.routes}: use 1 to 220 (the suite's routes)")
    py = sys.executable
    # workload -> (command, the figure's pattern, whether more is faster)
    work = {"risk labels, frames/s": ([py, "bench/bench_risk.py", "--frames", "200"], r"risk labels: (\d+)", True),
            f"expert, {a.routes} routes, s": ([py, "bench/bench_malloc.py", "--drive", str(a.routes)],
                                              r"drive: ([\d.]+)", False)}
    if a.labels:
        work["stage-2 step, samples/s"] = ([py, "bench/bench_train.py", "--labels", a.labels, "--batches", "20",
                                            "--variants", ""], r"in-memory synthetic (\d+)", True)
    base = {k: v for k, v in os.environ.items() if k not in GLIBC_INITIAL}
    settings = {"drif": base, "glibc initial": {**base, **GLIBC_INITIAL}}
    print(f"{'workload':28s} {'drif':>9s} {'glibc':>9s} {'speed-up':>8s} {'faults drif':>12s} {'faults glibc':>13s}"
          f" {'sys drif':>9s} {'sys glibc':>10s} {'GiB drif':>9s} {'GiB glibc':>10s}")
    for name, (cmd, pattern, rate) in work.items():
        got = {s: [] for s in settings}
        for r in range(a.repeats):
            for s in (list(settings) if r % 2 == 0 else list(settings)[::-1]):
                env = settings[s]
                out, flt, sys_t, rss = child(cmd, env)
                m = re.search(pattern, out)
                if m is None:
                    raise SystemExit(f"{' '.join(cmd)}: no figure matching {pattern!r} in:\n{out}")
                got[s].append((float(m.group(1)), flt, sys_t, rss))
        med = {s: [statistics.median(r[i] for r in rows) for i in range(4)] for s, rows in got.items()}
        d, g = med["drif"], med["glibc initial"]
        up = d[0] / g[0] if rate else g[0] / d[0]
        print(f"{name:28s} {d[0]:9.1f} {g[0]:9.1f} {up:8.2f} {d[1]:12.0f} {g[1]:13.0f} {d[2]:9.1f} {g[2]:10.1f} {d[3]:9.2f} {g[3]:10.2f}")


if __name__ == "__main__":
    main()
