"""Self-contained C files of casadi Functions, with a flat ``int NAME_eval(const double* x, double* y)`` entry point.

An exoskeleton's embedded controller runs at 1 kHz without Python: casadi generates dependency-free C for the
controller (VHC polynomials, K(tau) table, feedback transformation with the symbolic dynamics; the Function is
built by :func:`imupipe.control.export.controller_function`); this module writes it with a wrapper with static
work arrays (sizes known at generation time, so no allocation at run time), and compiles it with the system
compiler and calls it through ctypes for checking. It was ``imupipe.control.codegen`` until 0.3.0: files are written in io.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from imupipe.errors import ImupipeError
from imupipe.io.atomic import ensure_dir, write_text


@dataclass(frozen=True)
class CExport:
    """Files of one exported function and its flat interface sizes."""

    name: str
    source: Path
    header: Path
    wrapper: Path
    n_in: int
    n_out: int


def flatten(fn: ca.Function, name: str) -> ca.Function:
    """The same function with all inputs stacked in one column vector and all outputs in another."""
    ins = [ca.MX.sym(fn.name_in(i), fn.size_in(i)) for i in range(fn.n_in())]
    outs = fn.call(ins)
    return ca.Function(
        name, [ca.vertcat(*[ca.vec(x) for x in ins])], [ca.vertcat(*[ca.vec(y) for y in outs])], ["x"], ["y"]
    )


def export_c(fn: ca.Function, out_dir: str | Path, name: str) -> CExport:
    """Generate ``NAME.c``/``NAME.h`` (casadi) and ``NAME_api.c`` (flat wrapper) in ``out_dir``."""
    flat = flatten(fn, name)
    out_dir = ensure_dir(out_dir)  # a path that cannot be a folder: one line naming it
    gen = ca.CodeGenerator(
        f"{name}.c", {"with_header": True, "casadi_real": "double", "casadi_int": "long long int"}
    )
    gen.add(flat)
    gen.generate(str(out_dir) + "/")
    sz_arg, sz_res, sz_iw, sz_w = flat.sz_arg(), flat.sz_res(), flat.sz_iw(), flat.sz_w()
    wrapper = out_dir / f"{name}_api.c"
    write_text(
        wrapper,
        f"""/* Flat entry point for {name}: x[{flat.nnz_in(0)}] -> y[{flat.nnz_out(0)}]. Not thread-safe (static work). */
#include "{name}.h"

int {name}_eval(const double* x, double* y) {{
  static const casadi_real* arg[{max(sz_arg, 1)}];
  static casadi_real* res[{max(sz_res, 1)}];
  static casadi_int iw[{max(sz_iw, 1)}];
  static casadi_real w[{max(sz_w, 1)}];
  arg[0] = x;
  res[0] = y;
  return {name}(arg, res, iw, w, 0);
}}
""",
    )
    return CExport(
        name, out_dir / f"{name}.c", out_dir / f"{name}.h", wrapper, int(flat.nnz_in(0)), int(flat.nnz_out(0))
    )


def compile_shared(export: CExport, out_dir: Path | None = None) -> Path:
    """Compile the export into a shared library with the system C compiler (``cc``)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise ImupipeError("codegen: no C compiler (cc/gcc) on PATH to build the exported controller")
    lib = (out_dir or export.source.parent) / f"lib{export.name}.so"
    cmd = [cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(export.source), str(export.wrapper), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise ImupipeError(
            f"codegen: compiling {export.source.name} failed: {proc.stderr.strip().splitlines()[:1]}"
        )
    return lib


class CompiledFunction:
    """A compiled flat export called through ctypes (for tests and benchmarks)."""

    def __init__(self, lib_path: Path, export: CExport) -> None:
        self._lib = ctypes.CDLL(str(lib_path))
        self._fn = getattr(self._lib, f"{export.name}_eval")
        self._fn.argtypes = [ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
        self._fn.restype = ctypes.c_int
        self.n_in, self.n_out = export.n_in, export.n_out

    def __call__(self, x: np.ndarray) -> np.ndarray:
        xin = np.ascontiguousarray(np.asarray(x, dtype=float).ravel())
        if xin.size != self.n_in:
            raise ValueError(f"expected {self.n_in} inputs, got {xin.size}")
        y = np.zeros(self.n_out)
        rc = self._fn(
            xin.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
            y.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        )
        if rc != 0:
            raise ImupipeError(f"exported function returned error code {rc}")
        return y


def time_per_call_c(export: CExport, x: np.ndarray, *, calls: int = 100000) -> float:
    """Seconds per call of the compiled function, timed by a C loop (no Python overhead)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise ImupipeError("codegen: no C compiler (cc/gcc) on PATH")
    d = export.source.parent
    xs = ", ".join(f"{v:.17g}" for v in np.asarray(x, dtype=float).ravel())
    main = d / f"{export.name}_bench.c"
    main.write_text(
        f"""#include <stdio.h>
#include <time.h>
int {export.name}_eval(const double* x, double* y);
int main(void) {{
  double x[{export.n_in}] = {{{xs}}}; double y[{export.n_out}]; double acc = 0; struct timespec a, b;
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (long i = 0; i < {calls}; ++i) {{ x[0] += 1e-12; {export.name}_eval(x, y); acc += y[0]; }}
  clock_gettime(CLOCK_MONOTONIC, &b);
  printf("%.9e %g\\n", ((b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec)) / {calls}, acc);
  return 0;
}}
""",
        encoding="utf-8",
    )
    exe = d / f"{export.name}_bench"
    subprocess.run(
        [cc, "-O2", "-o", str(exe), str(main), str(export.source), str(export.wrapper), "-lm"],
        check=True,
        capture_output=True,
    )
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    return float(out[0])
