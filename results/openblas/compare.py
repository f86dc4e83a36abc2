"""Writes the table of this experiment's README from the run folders (no simulation, no training).

    python results/openblas/compare.py      # prints the table and writes it into README.md

Each run here (``<setting>/runs/<name>/seed_<s>``: ``chosen``, OpenBLAS's own choice of kernels on
this machine, or ``skylakex``, ``OPENBLAS_CORETYPE=SkylakeX``; ``pinned/`` and ``pinned_skylakex/``
the same under drif's pin) against every earlier run of its variant and seed that drove the same
weights (the same stage-2 sha256, or none: a rule row), by route records equal less wall time, and
which routes (by index in the suite) drove otherwise.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import driven, load_runs, write_blocks  # noqa: E402

SETTINGS = ("chosen", "skylakex", "pinned", "pinned_skylakex")
#: earlier runs, by the machine that made them: (folder of results/, CPU type and OpenBLAS kernels)
EARLIER = (("runs", "AVX-512 EPYC, family 25, model 17 (its own choice: SkylakeX's)"),
           ("cpu_type/epyc_f25m1/runs", "AVX2 EPYC, family 25, model 1 (Haswell's)"),
           ("sweep_from_nothing/runs", "AVX2 EPYC (Haswell's)"))


def differing(a: list, b: list) -> tuple[str, str]:
    """(equal/both, the suite indices of the routes that differ) over the routes both runs drove."""
    x, y = ({r["route_id"]: (r["index"], driven(r)) for r in recs} for recs in (a, b))
    both = sorted(set(x) & set(y), key=lambda k: x[k][0])
    off = [str(x[k][0]) for k in both if x[k][1] != y[k][1]]
    return f"{len(both) - len(off)}/{len(both)}", ", ".join(off) or "—"


def table() -> str:
    lines = ["| setting | run | seed | OpenBLAS here | against | its CPU | equal route records | routes otherwise | DS (here / there) |",
             "|---|---|---|---|---|---|---|---|---|"]
    earlier = {folder: load_runs(os.path.join(ROOT, "results", os.path.dirname(folder))) for folder, _ in EARLIER}
    for setting in SETTINGS:
        here = load_runs(os.path.join(HERE, setting))
        for name in sorted(here):
            for seed, x in sorted(here[name].items()):
                mine = (x["provenance"].get("checkpoint_sha256") or {}).get("stage2")
                core = x["provenance"]["cpu"].get("openblas") or x["provenance"]["cpu"]["env"].get("OPENBLAS_CORETYPE") or "Haswell (chosen)"
                for folder, cpu in EARLIER:
                    e = earlier[folder].get(name, {}).get(seed)
                    if e is None or (e["provenance"].get("checkpoint_sha256") or {}).get("stage2") != mine:
                        continue
                    same, off = differing(x["records"], e["records"])
                    lines.append(f"| `{setting}` | `{name}` | {seed} | {core} | `../{folder}/` | {cpu} | {same} | {off} | "
                                 f"{x['metrics']['DS']:.2f} / {e['metrics']['DS']:.2f} |")
    return "\n".join(lines)


def main():
    write_blocks(os.path.join(HERE, "README.md"), (("openblas", table()),))


if __name__ == "__main__":
    main()
