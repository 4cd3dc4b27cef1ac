"""hwbc: balancing with hierarchical whole-body control (Henze, Dietrich & Ott, RA-L 2016) in MuJoCo."""

import os

# Small matrices: BLAS threads only cost (DESIGN.md §8). Must be set before numpy loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

__version__ = "0.1.0"
