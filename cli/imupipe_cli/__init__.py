"""The imupipe command line: parses arguments and config, calls the library, holds no science."""

import os

# One BLAS/OpenMP thread unless the user chose otherwise, set before numpy loads: the matrices here are small
# (no speed-up from threads), and the summation order of a threaded BLAS depends on the thread count, so
# results would differ in their last digits between `run` and a batch worker, or between machines.
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
