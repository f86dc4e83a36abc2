"""drif: Data-Driven Risk Fields (DRiF), reproduced closed-loop in highway-env.

Importing drif pins the CPU kernels numpy and torch may pick, so that every x86-64 machine with
AVX2 computes what an AVX2-only machine computes. Numpy and MKL/oneDNN choose their float
kernels by CPU feature level, and the AVX-512 ones round differently in the last bit: before
the pin, an AVX2-only machine built 11 of 220 routes of the suite differently from the AVX-512
machines. The pins take effect only if they are set before numpy and torch are first imported
(``python -m drif.run`` and ``python -m drif.report`` import drif first); a variable already in
the environment is left as it is. ``drif.run.numerics`` checks and records what a run got.
"""
import os

__version__ = "0.1.0"

#: environment variable -> value: the kernel pins (AVX2 at most)
KERNEL_PINS = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",   # numpy's AVX-512 dispatch targets
    "ATEN_CPU_CAPABILITY": "avx2",                                  # torch's own CPU kernels
    "ONEDNN_MAX_CPU_ISA": "AVX2",                                   # convolutions
    "MKL_CBWR": "AVX2",                                             # matrix products (MKL's reproducible mode)
}
for _k, _v in KERNEL_PINS.items():
    os.environ.setdefault(_k, _v)
