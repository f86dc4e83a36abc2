"""Which OpenBLAS kernels does numpy run here, and do they compute what other machines' do?
In fresh processes that differ only in ``OPENBLAS_CORETYPE``, 20,000 dot products of random
2-vectors (the size highway-env takes at every step) and 2,000 of 3-, 4- and 16-vectors, and
``np.linalg.norm`` of the 2-vectors; prints the kernels OpenBLAS reports, a hash of the results
and how many of the 2-vector dots equal both products rounded then summed (Haswell's ddot) and
equal the second product fused onto the first (SkylakeX's).

    python bench/blas_probe.py

The first row is drif's pin (``OPENBLAS_CORETYPE=Haswell`` where the CPU has AVX2 and FMA;
drif/__init__); the second OpenBLAS's own choice by CPU model (numpy imported before drif, the
variable unset); the third an empty value, which is not that choice: OpenBLAS finds no core of
that name and picks by CPU features alone (its AVX-512 kernels wherever AVX-512 is). Equal hashes: equal arithmetic, on this machine or across
machines. Kernels this CPU cannot run are skipped. Asserts nothing; results/openblas/ has the
figures of the machines met.
"""
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
SETTINGS = {"as drif runs (its pin)": None, "OpenBLAS's own choice": "own", "OPENBLAS_CORETYPE= (empty)": "",
            "Haswell": "Haswell",
            "SkylakeX": "SkylakeX", "Sandybridge (AVX, no FMA)": "Sandybridge"}
NEEDS = {"SkylakeX": {"avx512f", "avx512dq", "avx512bw", "avx512vl"}, "Sandybridge": {"avx"}}


def child() -> None:
    sys.path.insert(0, os.path.join(ROOT, "src"))
    import hashlib
    from fractions import Fraction as F
    if "--own" in sys.argv:
        import numpy  # noqa: F401  (before drif, so OpenBLAS loads with the variable unset)
    import drif  # noqa: F401  (otherwise first: its pins)
    import numpy as np
    from drif.run import openblas_core
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(20000, 2)) * 30, rng.normal(size=(20000, 2))
    dots = np.array([np.dot(x, y) for x, y in zip(a, b)])
    out = [dots, np.array([np.linalg.norm(x) for x in a])]
    for n in (3, 4, 16):
        x, y = rng.normal(size=(2000, n)), rng.normal(size=(2000, n))
        out.append(np.array([np.dot(u, v) for u, v in zip(x, y)]))
    plain = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    fused = np.array([float(F(x[1]) * F(y[1]) + F(float(x[0] * y[0]))) for x, y in zip(a[:2000], b[:2000])])
    digest = hashlib.sha256(b"".join(o.tobytes() for o in out)).hexdigest()[:12]
    print(f"{openblas_core()} {digest} {np.mean(dots == plain):.3f} {np.mean(dots[:2000] == fused):.3f}")


def main():
    if "--child" in sys.argv:
        return child()
    sys.path.insert(0, os.path.join(ROOT, "src"))
    import drif
    flags, NEEDS["Haswell"] = drif._cpu_flags(), drif.HASWELL_FLAGS
    print(f"pin here: {drif.BLAS_PINS or 'none (no AVX2 and FMA)'}")
    print(f"{'setting':30s} {'kernels':10s} {'hash':12s} {'=both rounded':>14s} {'=2nd fused':>11s}")
    base = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    for label, value in SETTINGS.items():
        if value in NEEDS and not NEEDS[value] <= flags:
            print(f"{label:30s} skipped: this CPU cannot run them")
            continue
        env = base if value in (None, "own") else dict(base, OPENBLAS_CORETYPE=value)
        out = subprocess.run([sys.executable, __file__, "--child"] + ["--own"] * (value == "own"), env=env,
                             capture_output=True, text=True)
        line = out.stdout.strip().split() or [(out.stderr.strip().splitlines() or ["no output"])[-1]]
        print(f"{label:30s} " + " ".join(f"{c:>10s}" if i == 0 else f"{c:>12s}" for i, c in enumerate(line)))


if __name__ == "__main__":
    main()
