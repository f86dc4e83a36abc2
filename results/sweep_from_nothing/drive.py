"""Run the default sweep from an empty cache, one run per process, in the order Hydra's
``python -m drif.run -m '+ablation=glob(*)' seed=0,1,2`` runs it, and time every process.

    python results/sweep_from_nothing/drive.py --stop-at 15:25        # UTC; starts no run after it
    python results/sweep_from_nothing/drive.py --folder results/sweep_narrow_heads   # another sweep

``--folder`` (default: this one) holds the sweep's runs, logs and ``jobs.csv``; its cache is
``cache/<the folder's name>`` unless ``--cache`` names another. ``--ablations`` and ``--seeds``
run a part of the sweep or more seeds (``--by-seed``: seeds outer, so each seed's variants are
made together), e.g. ``--folder results/more_seeds --cache cache/sweep_narrow_heads --ablations
drif,tfpp --seeds 3,4,5 --by-seed``; ``--set KEY=VALUE`` adds an override to every run (e.g.
``--set dense_heads=wide``, ../onramp_lead/).

Each run is ``python -m drif.run +ablation=<name> seed=<s> paths.cache=cache/<folder name>
paths.results=<folder> progress=false``: the sweep's own cache, so nothing built before is
reused, and its own results folder, so ``results/runs/`` is untouched (the config hash leaves
paths out, so a run here hashes as the committed run of the same variant where the recipe is the
same; with the narrow heads of 2026-12-19 that holds for the TF++ and rule rows only).
A finished run is skipped, as the runner skips it, so the same command resumes the sweep in a
later session. One process per run, not one Hydra multirun, so the sweep can stop between
runs (``--stop-at``, or the file ``STOP`` in this folder) without losing a half-made run's
build times. Each process's wall time, start to exit, is appended to ``jobs.csv``; each run's
log goes to ``logs/``. ``python results/sweep_from_nothing/status.py`` sums them.

Set ``PYTHONPATH`` to a clean checkout's ``src`` to run a fixed commit while editing this one.
"""
import argparse
import csv
import datetime as dt
import glob
import os
import platform
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
SEEDS = (0, 1, 2)


def cpu_name() -> str:
    """The first processor's model name, with its x86 family and model where /proc/cpuinfo has
    them ("AMD EPYC" alone names two CPU types, whose closed loops differ on a few routes: ../cpu_type/)."""
    fields = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if not line.strip():
                    break
                key, _, value = line.partition(":")
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    name = fields.get("model name") or platform.processor() or "unknown"
    if "cpu family" in fields and "model" in fields:
        name += f", family {fields['cpu family']} model {fields['model']}"
    return name


def deadline_at(hhmm: str, now: dt.datetime) -> dt.datetime:
    """The next time of day ``hhmm`` (UTC) from ``now``: tomorrow's where today's has passed, so a
    sweep started before midnight with ``--stop-at 01:30`` runs until then."""
    try:
        h, m = (int(x) for x in hhmm.split(":"))
        at = now.replace(hour=h, minute=m, second=0, microsecond=0)
    except ValueError:
        sys.exit(f"--stop-at {hhmm!r}: give a UTC time of day as HH:MM, e.g. --stop-at 15:25")
    return at if at > now else at + dt.timedelta(days=1)


def jobs(names=None, seeds=SEEDS, by_seed: bool = False) -> list[tuple[str, int]]:
    """Hydra's order: the ablation glob (its options sorted) outer, the seeds inner (``by_seed``:
    the other way round). ``names``: a part of the glob (default: all of it)."""
    every = sorted(os.path.splitext(os.path.basename(p))[0] for p in glob.glob(os.path.join(ROOT, "conf", "ablation", "*.yaml")))
    unknown = sorted(set(names or ()) - set(every))
    if unknown:
        sys.exit(f"--ablations: no conf/ablation/{unknown[0]}.yaml; the variants are {', '.join(every)}")
    names = [n for n in every if names is None or n in names]
    return [(n, s) for s in seeds for n in names] if by_seed else [(n, s) for n in names for s in seeds]


def finished(folder: str, name: str, seed: int) -> bool:
    return os.path.exists(os.path.join(folder, "runs", name, f"seed_{seed}", "run.json"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stop-at", help="HH:MM UTC: start no run after its next occurrence")
    ap.add_argument("--folder", default=HERE, help="the sweep's folder (runs, logs, jobs.csv); its cache is cache/<its name>")
    ap.add_argument("--cache", help="the cache to use instead of cache/<the folder's name>")
    ap.add_argument("--ablations", help="comma-separated variants (default: every conf/ablation/*.yaml)")
    ap.add_argument("--seeds", default=",".join(map(str, SEEDS)), help="comma-separated seeds (default: 0,1,2)")
    ap.add_argument("--by-seed", action="store_true", help="seeds outer: each seed's variants one after another")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a Hydra override added to every run (repeatable), e.g. --set dense_heads=wide")
    a = ap.parse_args()
    folder = os.path.abspath(a.folder)
    results = os.path.relpath(folder, ROOT)
    cache = a.cache or os.path.join("cache", os.path.basename(folder))
    todo = jobs(a.ablations.split(",") if a.ablations else None, [int(x) for x in a.seeds.split(",")], a.by_seed)
    deadline = None
    if a.stop_at:
        at = deadline_at(a.stop_at, dt.datetime.now(dt.timezone.utc))
        print(f"starting no run after {at:%Y-%m-%d %H:%M} UTC", flush=True)
        deadline = at.timestamp()
    os.makedirs(os.path.join(folder, "logs"), exist_ok=True)
    table = os.path.join(folder, "jobs.csv")
    fields = ["name", "seed", "start_utc", "end_utc", "process_s", "rc", "cpu", "pythonpath"]
    for name, seed in todo:
        if finished(folder, name, seed):
            print(f"{name} seed {seed}: finished, skipped", flush=True)
            continue
        if os.path.exists(os.path.join(folder, "STOP")) or (deadline is not None and time.time() > deadline):
            print(f"stopping before {name} seed {seed} (STOP file or --stop-at)", flush=True)
            return
        cmd = [sys.executable, "-m", "drif.run", f"+ablation={name}", f"seed={seed}", f"paths.cache={cache}",
               f"paths.results={results}", "progress=false", *a.set]
        start = time.time()
        print(f"{dt.datetime.now(dt.timezone.utc):%H:%M:%S} {name} seed {seed}: {' '.join(cmd[1:])}", flush=True)
        with open(os.path.join(folder, "logs", f"{name}_seed{seed}.log"), "a") as log:
            rc = subprocess.run(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                                env=dict(os.environ, PYTHONUNBUFFERED="1")).returncode   # the log as it happens
        end = time.time()
        row = {"name": name, "seed": seed, "start_utc": dt.datetime.fromtimestamp(start, dt.timezone.utc).isoformat(timespec="seconds"),
               "end_utc": dt.datetime.fromtimestamp(end, dt.timezone.utc).isoformat(timespec="seconds"),
               "process_s": round(end - start, 1), "rc": rc, "cpu": cpu_name(), "pythonpath": os.environ.get("PYTHONPATH", "")}
        new = not os.path.exists(table)
        with open(table, "a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            if new:
                w.writeheader()
            w.writerow(row)
        print(f"  {row['process_s']} s, rc {rc}", flush=True)
        if rc != 0:
            print(f"  {name} seed {seed} failed; see {results}/logs/{name}_seed{seed}.log", flush=True)


if __name__ == "__main__":
    main()
