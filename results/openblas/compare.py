"""Writes the table of this experiment's README from the run folders (no simulation, no training).

    python results/openblas/compare.py      # prints the table and writes it into README.md

Each run here (``<setting>/runs/<name>/seed_<s>``: before drif's pin, ``haswell/`` with this
session's shell's ``OPENBLAS_CORETYPE=Haswell`` and ``skylakex/`` with ``OPENBLAS_CORETYPE=SkylakeX``;
under the pin, ``pinned/`` with the variable unset, so that drif sets it, and ``pinned_skylakex/``
with ``SkylakeX``, which lifts it) against every earlier run of its variant and seed that drove the same
weights (the same stage-2 sha256, or none: a rule row), by route records equal less wall time, and
which routes (by index in the suite) drove otherwise.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import equal_records, load_runs, routes_apart, stage2_digest, write_blocks  # noqa: E402

SETTINGS = ("haswell", "skylakex", "pinned", "pinned_skylakex")
#: what the runs made before the pin had in OPENBLAS_CORETYPE (they did not record it)
BEFORE_PIN = {"haswell": "Haswell (the shell's; not recorded)", "skylakex": "SkylakeX (not recorded)"}
#: earlier runs, by the machine that made them: (folder of results/, CPU type)
EARLIER = (("sweep_narrow_heads/runs", "AVX-512 EPYC, family 25, model 17 (kernels not recorded)"),
           ("cpu_type/epyc_f25m1/runs", "AVX2 EPYC, family 25, model 1 (no AVX-512 kernels)"),
           ("sweep_from_nothing/runs", "AVX2 EPYC (no AVX-512 kernels)"),
           ("more_seeds/runs", "seeds 3-5: AVX-512 EPYC, family 25, model 17 (kernels not recorded)"),
           ("cpu_type/zen5/runs", "AVX-512 EPYC, family 26, model 2 (kernels not recorded)"))


def differing(a: list, b: list) -> tuple[str, str]:
    """(equal/both, the suite indices of the routes that differ) over the routes both runs drove."""
    return "{}/{}".format(*equal_records(a, b)), ", ".join(map(str, routes_apart(a, b))) or "—"


def table() -> str:
    lines = ["| setting | run | seed | OpenBLAS here | against | its CPU | equal route records | routes otherwise | DS (here / there) |",
             "|---|---|---|---|---|---|---|---|---|"]
    earlier = {folder: load_runs(os.path.join(ROOT, "results", os.path.dirname(folder))) for folder, _ in EARLIER}
    for setting in SETTINGS:
        here = load_runs(os.path.join(HERE, setting))
        for name in sorted(here):
            for seed, x in sorted(here[name].items()):
                mine = stage2_digest(x)
                cpu_here = x["provenance"]["cpu"]
                core = cpu_here.get("openblas") or BEFORE_PIN[setting]
                if "OPENBLAS_CORETYPE" in cpu_here["env"]:
                    core += f" (`OPENBLAS_CORETYPE={cpu_here['env']['OPENBLAS_CORETYPE'] or ''}`)"
                for folder, cpu in EARLIER:
                    e = earlier[folder].get(name, {}).get(seed)
                    if e is None or stage2_digest(e) != mine:
                        continue
                    same, off = differing(x["records"], e["records"])
                    lines.append(f"| `{setting}` | `{name}` | {seed} | {core} | `../{folder}/` | {cpu} | {same} | {off} | "
                                 f"{x['metrics']['DS']:.2f} / {e['metrics']['DS']:.2f} |")
    return "\n".join(lines)


def main():
    write_blocks(os.path.join(HERE, "README.md"), (("openblas", table()),))


if __name__ == "__main__":
    main()
