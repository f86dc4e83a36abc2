"""drif: Data-Driven Risk Fields (DRiF), reproduced closed-loop in highway-env.

Importing drif keeps numpy off its AVX-512 kernels, so that an AVX-512 machine's simulator
computes what an AVX2 machine's does: numpy picks its float64 kernels (sin, cos, arctan2, exp,
...) by CPU feature level, and the AVX-512 ones can round differently in the last bit. Before
this pin an AVX2-only machine built 11 of 220 routes of the suite differently from the earlier
machines. Checked on an AVX-512 Xeon: with the pin it builds the AVX2 machine's suite and
training data, without it the earlier machines' suite (``tests/test_sim.py`` holds the digest).
On an AVX2 machine, switching numpy's AVX2 kernels off as well leaves the suite as it is.
The pin takes effect only if it is set before numpy is first imported (``python -m drif.run``,
``drif.report``, ``drif.figures`` and ``drif.collect`` import drif first, and worker processes
inherit the environment); a value already in the environment is left as it is, and so is
numpy's own ``NPY_ENABLE_CPU_FEATURES``. ``drif.run.check_kernel_pins`` refuses a run that got
AVX-512 kernels anyway, and ``drif.run.cpu_level`` records what it got.

Importing drif also sets MKL's conditional numerical reproducibility (``MKL_CBWR=AVX2``) for
torch, unless the environment has a value (an empty one lifts the pin: MKL then makes its own
choice, as it did for the archived runs made before the pin, ``results/blind_recipe/`` and the
other archives). ``bench/pin_probe.py`` shows it changes what torch trains on both CPU types of
this project, and the default's runs of before 2026-12-19 (``results/wide_heads_recipe/``) were made
with it set on the command line, so with the pin the default command retrained their weights on the
same CPU type.
It must be set before torch loads MKL; ``drif.run.check_kernel_pins`` refuses a run in a
process that imported torch before drif without a value in the environment.

Importing drif also caps oneDNN, which runs torch's convolutions on the CPU, at AVX2
(``ONEDNN_MAX_CPU_ISA=AVX2``), unless the environment has a value. On an AVX2 machine it
changes nothing (``bench/pin_probe.py`` gives the same hash with and without it, on the AMD
EPYC that made most default runs). On an AVX-512 AMD EPYC (Zen 4) it makes torch train what the
AVX2 EPYC trains: the probe's hash becomes the AVX2 machine's, and the default's seed-0 stage 1
retrained there came out byte for byte as committed (README, determinism). On the AVX-512
Intel Xeon it changes the training too, but not to the EPYC's (results/determinism/README.md),
so learned checkpoints and their metrics are bit-reproducible across the AMD machines and on
the same CPU type otherwise. oneDNN reads the cap at its first convolution; a value in the
environment wins (the default runs made on the Xeon were made without the cap).

Importing drif also raises glibc's mmap threshold to 32 MiB and its trim threshold to 1 GiB
(``drif.MALLOC``). glibc serves an array above its mmap threshold (128 KiB at start, raised as
mapped blocks are freed) with a fresh mmap, and gives the top of its heap back to the kernel
above its trim threshold (twice the mmap threshold), so a temporary of that size is paged in
afresh, one fault per 4 KiB: a stage-2 epoch took 22 million faults and 74 s of system time.
The temporaries of a training step and of the risk labels are of that size;
``bench/bench_malloc.py`` measures what it costs. Allocation changes no arithmetic (torch
aligns its buffers to 64 bytes either way); README's Speed section has the checks. A value in
the environment (``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TRIM_THRESHOLD_``, or the matching
``glibc.malloc`` entry of ``GLIBC_TUNABLES``) is left as it is. Off Linux, or where ``mallopt``
refuses, nothing is done; an allocator put in with ``LD_PRELOAD`` may accept the call and ignore
it, so the record then says more than happened.

Importing drif also sets numpy's OpenBLAS to its Haswell kernels (``OPENBLAS_CORETYPE=Haswell``)
where the CPU has AVX2 and FMA, unless the environment has a value. OpenBLAS picks its kernels by
CPU when numpy loads it: by its table Haswell's (or older ones) on the AVX2 EPYCs and its AVX-512
ones (SkylakeX's) on AVX-512 machines (asked of the library on the AVX-512 EPYC of family 26:
SkylakeX). Their ``ddot`` rounds a dot product of 2-vectors otherwise (Haswell's rounds both
products, SkylakeX's fuses the second multiply-add: about a quarter of random pairs differ in the
last bit), and highway-env takes ``np.dot`` and ``np.linalg.norm`` of 2-vectors at every step.
So the closed loop drove 1-10 of 220 routes otherwise on the default sweep's machine (an AVX-512
EPYC of family 25) than on the AVX2 ones, the rule-based agents' too; on the family-26 EPYC,
``OPENBLAS_CORETYPE=SkylakeX`` drives the sweep's records and ``Haswell`` the AVX2 EPYC's
(results/openblas/; ``bench/blas_probe.py`` shows the kernels' arithmetic). An empty value is not
OpenBLAS's own choice: it then picks by CPU features alone. Like numpy's pin it must be set
before numpy is first imported; ``drif.run.check_kernel_pins`` refuses a run whose OpenBLAS runs
other kernels than the pin names while the pin is in the environment.
"""
import ctypes
import os
import sys

__version__ = "0.1.0"

#: numpy's AVX-512 dispatch targets (numpy 2.4 names), switched off
NUMPY_OFF = ("X86_V4", "AVX512_ICL", "AVX512_SPR")
#: environment variable -> value
KERNEL_PINS = {"NPY_DISABLE_CPU_FEATURES": " ".join(NUMPY_OFF)}
#: torch's side: MKL's reproducible branch and oneDNN's ISA cap, each set unless the environment has a value
TORCH_PINS = {"MKL_CBWR": "AVX2", "ONEDNN_MAX_CPU_ISA": "AVX2"}
#: the variables a run records (``provenance.cpu.env``): the pin, numpy's opposite, the
#: torch-side ones bench/pin_probe.py tries, and numpy's OpenBLAS core type and cache size
NUMERICS_ENV = ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES", "MKL_CBWR", "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA",
                "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
if "NPY_ENABLE_CPU_FEATURES" not in os.environ:       # numpy refuses both at once
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", KERNEL_PINS["NPY_DISABLE_CPU_FEATURES"])
#: True when torch was loaded before drif set MKL_CBWR, so MKL may not have seen the pin
MKL_PIN_LATE = globals().get("MKL_PIN_LATE", False) or ("torch" in sys.modules
                                                        and "MKL_CBWR" not in os.environ)   # kept across reloads
for _name, _value in TORCH_PINS.items():
    os.environ.setdefault(_name, _value)
del _name, _value


def _cpu_flags() -> set:
    """The first processor's feature flags from /proc/cpuinfo (empty off Linux)."""
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if ln.startswith("flags"):
                    return set(ln.partition(":")[2].split())
    except OSError:
        pass
    return set()


#: numpy's OpenBLAS kernels: Haswell's wherever they can run (AVX2 and FMA), so that AVX-512
#: machines compute numpy's dot products as AVX2 ones do; nothing where they cannot
#: (``drif.run.openblas_core`` says which ones a process got; a late pin is refused there)
HASWELL_FLAGS = frozenset({"avx2", "fma"})        # what OpenBLAS's Haswell kernels need
BLAS_PINS = {"OPENBLAS_CORETYPE": "Haswell"} if HASWELL_FLAGS <= _cpu_flags() else {}
if BLAS_PINS:
    os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_PINS["OPENBLAS_CORETYPE"])

#: glibc mallopt parameter -> (its number, the value drif sets, the environment variable and the
#: GLIBC_TUNABLES name that override it). 32 MiB is the largest mmap threshold glibc accepts on
#: 64-bit machines.
MALLOC_TUNING = {"M_TRIM_THRESHOLD": (-1, 1 << 30, "MALLOC_TRIM_THRESHOLD_", "glibc.malloc.trim_threshold"),
                 "M_MMAP_THRESHOLD": (-3, 32 << 20, "MALLOC_MMAP_THRESHOLD_", "glibc.malloc.mmap_threshold")}


def _tune_malloc() -> dict:
    """Apply ``MALLOC_TUNING`` where the environment has no value; return what was set."""
    if not sys.platform.startswith("linux"):
        return {}
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):   # no mallopt: nothing to tune
        return {}
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    tunables = os.environ.get("GLIBC_TUNABLES", "")
    return {name: value for name, (param, value, env, tunable) in MALLOC_TUNING.items()
            if env not in os.environ and tunable not in tunables and mallopt(param, value) == 1}


#: what importing drif set (recorded in a run's provenance, ``cpu.malloc``)
MALLOC = _tune_malloc()
#: the allocator variables a run records beside ``NUMERICS_ENV`` (``provenance.cpu.env``)
ALLOCATOR_ENV = tuple(v[2] for v in MALLOC_TUNING.values()) + ("GLIBC_TUNABLES",)
