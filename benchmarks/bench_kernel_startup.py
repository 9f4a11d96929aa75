"""What loading the compiled kernels costs a process, and what each way of cutting it saves.

    python benchmarks/bench_kernel_startup.py                  # 5 fresh processes per row
    python benchmarks/bench_kernel_startup.py --repeats 9 --only base activate noblas
    python benchmarks/bench_kernel_startup.py --savings     # what the kernels save per solve

Each row runs ``python -c`` in a fresh interpreter (the kernels already in numba's disk
cache: run one solve with ``QUADRUPED_GUI_KERNELS=numba`` first) and takes the CPU time
(user + system) of that process.  "base" imports ``quadruped_gui.nlp.problem`` (what a
solve imports anyway); each other row adds one way of loading the kernels, and its cost
is its median less base's.  Printed: median CPU and wall seconds per row, and the cost
over base.  The rows:

- ``numba``: ``import numba`` only.
- ``activate``: ``kernels.activate()`` as the solver calls it (9 kernels).
- ``noblas``: the same with ``scipy.linalg.cython_blas`` made unimportable while it runs,
  so that numba's BLAS check (run when its array library is first loaded, whether or not
  a kernel uses BLAS; the kernels use none) finds none instead of importing scipy.linalg.
- ``euler6`` / ``noblas_euler6``: only the 6 kernels an Euler problem uses (lazy loading).
- ``one`` / ``noblas_one``: one kernel only (what a single larger kernel would cost).
- ``env``: ``activate`` with numba settings that skip optional start-up work
  (``NUMBA_DISABLE_INTEL_SVML``, ``NUMBA_DISABLE_PERFORMANCE_WARNINGS``,
  ``NUMBA_DISABLE_CUDA``, ``NUMBA_DISABLE_HSA``).
- ``thread``: ``activate`` in a thread while the main thread builds pace's problem,
  against ``build`` (the problem alone): whether the load overlaps under the GIL.
- ``llvmlite``: no numba at run time: ``llvmlite.binding`` alone loads the 9 kernels'
  object code (saved from numba's compiled libraries by ``--save-objects``) into an
  MCJIT engine and resolves their addresses (undefined symbols bound to a dummy: a timing
  of the load, the kernels are not called).
- ``cabi``: the same route carried through for one kernel: ``kinematics_values`` with its
  scratch passed in (no allocation) behind a C-ABI entry (``numba.cfunc``) whose object
  code ``--save-objects`` writes; the row loads it with ``llvmlite.binding``, calls it
  through ``ctypes`` and checks that its values are the numba kernel's to the bit (the
  process fails otherwise).  ``--save-objects`` prints the symbols the object leaves
  undefined and the call's time.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OBJ_DIR = Path(tempfile.gettempdir()) / "quadruped_gui_kernel_objects"

BASE = "from quadruped_gui.nlp import problem, kernels\n"
NOBLAS = ("import sys\n_m = object()\n_old = sys.modules.get('scipy.linalg.cython_blas', _m)\n"
          "sys.modules['scipy.linalg.cython_blas'] = None\n")
RESTORE = ("if _old is _m: del sys.modules['scipy.linalg.cython_blas']\n"
           "else: sys.modules['scipy.linalg.cython_blas'] = _old\n")
SUBSET = ("def _only(names):\n"
          "    import numpy as np\n"
          "    from quadruped_gui.srbd import NX, NU\n"
          "    xs, us = np.zeros((1, NX)), np.zeros((0, NU))\n"
          "    eye, lam, out, plan = np.eye(3), np.zeros(0), np.zeros(0), np.zeros((0, 0), np.int64)\n"
          "    calls = {'dv': lambda: kernels.dynamics_values(xs, us, 0.05, 1.0, 9.81, eye, eye, out),\n"
          "             'dj': lambda: kernels.dynamics_jacobian(xs, us, 0.05, 1.0, eye, eye, plan, out),\n"
          "             'dh': lambda: kernels.dynamics_hessian(xs, us, lam, 0.05, eye, eye, plan, out),\n"
          "             'kv': lambda: kernels.kinematics_values(xs[:0], out),\n"
          "             'kj': lambda: kernels.kinematics_jacobian(xs[:0], plan, out),\n"
          "             'kh': lambda: kernels.kinematics_hessian(xs[:0], lam, plan, out)}\n"
          "    def ex():\n"
          "        for n in names: calls[n]()\n"
          "    kernels._exercise = ex\n")
MODES = {
    "base": BASE,
    "numba": BASE + "import numba\n",
    "activate": BASE + "kernels.activate()\n",
    "noblas": BASE + NOBLAS + "kernels.activate()\n" + RESTORE,
    "euler6": BASE + SUBSET + "_only(['dv','dj','dh','kv','kj','kh'])\nkernels.activate()\n",
    "noblas_euler6": BASE + SUBSET + NOBLAS + "_only(['dv','dj','dh','kv','kj','kh'])\nkernels.activate()\n" + RESTORE,
    "one": BASE + SUBSET + "_only(['kv'])\nkernels.activate()\n",
    "noblas_one": BASE + SUBSET + NOBLAS + "_only(['kv'])\nkernels.activate()\n" + RESTORE,
    "env": BASE + "kernels.activate()\n",
    "llvmlite": BASE + (
        "import glob, ctypes\nimport llvmlite.binding as llvm\n"
        "llvm.initialize_native_target(); llvm.initialize_native_asmprinter()\n"
        "tm = llvm.Target.from_default_triple().create_target_machine()\n"
        "eng = llvm.create_mcjit_compiler(llvm.parse_assembly(''), tm)\n"
        "_dummy = ctypes.cast(ctypes.pythonapi.Py_IncRef, ctypes.c_void_p).value\n"
        f"for path in sorted(glob.glob('{OBJ_DIR}/*.o')):\n"
        "    for sym in open(path[:-2] + '.undef').read().split():\n"
        "        if not llvm.address_of_symbol(sym): llvm.add_symbol(sym, _dummy)\n"
        "    eng.add_object_file(llvm.ObjectFileRef.from_data(open(path, 'rb').read()))\n"
        "eng.finalize_object()\n"
        f"for path in sorted(glob.glob('{OBJ_DIR}/*.name')):\n"
        "    assert eng.get_function_address(open(path).read().strip())\n"),
    "cabi": BASE + (
        "import ctypes\nimport numpy as np\nimport llvmlite.binding as llvm\n"
        "llvm.initialize_native_target(); llvm.initialize_native_asmprinter()\n"
        "eng = llvm.create_mcjit_compiler(llvm.parse_assembly(''),"
        " llvm.Target.from_default_triple().create_target_machine())\n"
        f"eng.add_object_file(llvm.ObjectFileRef.from_data(open('{OBJ_DIR}/cabi.bin', 'rb').read()))\n"
        "eng.finalize_object()\n"
        "P = ctypes.POINTER(ctypes.c_double)\n"
        f"f = ctypes.CFUNCTYPE(None, P, ctypes.c_int64, P, P)(eng.get_function_address(open('{OBJ_DIR}/cabi.entry').read()))\n"
        f"xs, ref = np.load('{OBJ_DIR}/cabi_xs.npy'), np.load('{OBJ_DIR}/cabi_ref.npy')\n"
        "r, out = np.empty((3, 3)), np.zeros_like(ref)\n"
        "f(xs.ctypes.data_as(P), xs.shape[0], r.ctypes.data_as(P), out.ctypes.data_as(P))\n"
        "assert np.array_equal(out, ref) and 'numba' not in __import__('sys').modules\n"),
}
ENV_SETTINGS = {"NUMBA_DISABLE_INTEL_SVML": "1", "NUMBA_DISABLE_PERFORMANCE_WARNINGS": "1",
                "NUMBA_DISABLE_CUDA": "1", "NUMBA_DISABLE_HSA": "1"}


def thread_modes(example: str) -> dict:
    build = (BASE + "from quadruped_gui.files import scenario as sc\n"
             "import os\nos.environ['QUADRUPED_GUI_KERNELS'] = 'numpy'\n"
             f"s = sc.load_scenario('examples/{example}.json')\n")
    make = "p = problem.QuadrupedNLP(s)\np.initial_guess()\n"
    return {"build": build + make,
            "thread": build + "import threading\nt = threading.Thread(target=kernels.activate)\nt.start()\n"
                      + make + "t.join()\n"}


def run(code: str, env_extra: dict | None = None) -> tuple[float, float]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), **(env_extra or {}))
    env.pop("QUADRUPED_GUI_KERNELS", None)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, check=True)
    wall = time.perf_counter() - t0
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return c1.ru_utime - c0.ru_utime + c1.ru_stime - c0.ru_stime, wall


def save_objects() -> None:
    """Write each kernel's compiled object code, its undefined symbols and its entry's
    name to OBJ_DIR (for the ``llvmlite`` row)."""
    sys.path.insert(0, str(ROOT))
    from numba.core import codegen
    objects = {}
    plain = codegen.CPUCodeLibrary._unserialize.__func__

    def keep(cls, cg, state):  # the object code numba reads from its cache
        if state[1] == "object":
            objects[state[0]] = state[2][0]
        return plain(cls, cg, state)

    codegen.CPUCodeLibrary._unserialize = classmethod(keep)
    from quadruped_gui.nlp import kernels
    kernels.activate()
    OBJ_DIR.mkdir(exist_ok=True)
    for name in ("dynamics_values", "dynamics_jacobian", "dynamics_hessian", "kinematics_values",
                 "kinematics_jacobian", "kinematics_hessian", "accurate_values", "accurate_jacobian",
                 "accurate_hessian"):
        disp = getattr(kernels, name)
        (cres,) = disp.overloads.values()
        obj = objects[cres.library.name]
        (OBJ_DIR / f"{name}.o").write_bytes(obj)
        nm = subprocess.run(["nm", "-u", str(OBJ_DIR / f"{name}.o")], capture_output=True, text=True, check=True)
        (OBJ_DIR / f"{name}.undef").write_text("\n".join(line.split()[-1] for line in nm.stdout.splitlines()))
        (OBJ_DIR / f"{name}.name").write_text(cres.fndesc.llvm_func_name)
    save_cabi(kernels)


def save_cabi(kernels) -> None:
    """The ``cabi`` row's kernel: ``kinematics_values`` without allocation, behind a C entry."""
    import numba
    import numpy as np
    from numba import carray, types
    from quadruped_gui.srbd import FEET0, N_LEGS, NX, P0, Q0
    rot = kernels._rot

    @numba.njit
    def kin_values(xs, r, out):  # kernels.kinematics_values, its scratch r passed in
        for k in range(xs.shape[0]):
            x = xs[k]
            rot(x[Q0:Q0 + 4], r)
            for leg in range(N_LEGS):
                r0 = x[FEET0 + 3 * leg] - x[P0]
                r1 = x[FEET0 + 3 * leg + 1] - x[P0 + 1]
                r2 = x[FEET0 + 3 * leg + 2] - x[P0 + 2]
                for i in range(3):
                    out[3 * N_LEGS * k + 3 * leg + i] = r[0, i] * r0 + r[1, i] * r1 + r[2, i] * r2

    ptr = types.CPointer(types.float64)

    @numba.cfunc(types.void(ptr, types.int64, ptr, ptr), error_model="numpy")
    def entry(xs_p, n, r_p, out_p):
        kin_values(carray(xs_p, (n, NX)), carray(r_p, (3, 3)), carray(out_p, (n * 3 * N_LEGS,)))

    lib = entry._library
    (OBJ_DIR / "cabi.bin").write_bytes(lib._codegen._tm.emit_object(lib._final_module))
    (OBJ_DIR / "cabi.entry").write_text(entry.native_name)
    xs = np.random.default_rng(0).normal(size=(41, NX))
    ref = np.zeros(41 * 3 * N_LEGS)
    kernels.kinematics_values(xs, ref)
    np.save(OBJ_DIR / "cabi_xs.npy", xs)
    np.save(OBJ_DIR / "cabi_ref.npy", ref)
    nm = subprocess.run(["nm", "-u", str(OBJ_DIR / "cabi.bin")], capture_output=True, text=True, check=True)
    print("cabi: undefined symbols:", " ".join(line.split()[-1] for line in nm.stdout.splitlines()))
    r, out = np.empty((3, 3)), np.zeros_like(ref)
    import ctypes
    p = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (xs, r, out)]
    t0 = time.perf_counter()
    for _ in range(1000):
        entry.ctypes(p[0], 41, p[1], p[2])
    print(f"cabi: one call through ctypes on 41 knots: {(time.perf_counter() - t0) * 1e3:.1f} us; "
          f"the numba dispatcher's: ", end="")
    t0 = time.perf_counter()
    for _ in range(1000):
        kernels.kinematics_values(xs, out)
    print(f"{(time.perf_counter() - t0) * 1e3:.1f} us")


def savings(repeats: int) -> None:
    """Per example and transcription, in one process with the kernels loaded: the CPU
    seconds of ``solve`` with the numpy blocks and with the kernels (interleaved, median
    of ``repeats``), i.e. what the kernels save a solve, against which their start-up is
    weighed."""
    sys.path.insert(0, str(ROOT))
    os.chdir(ROOT)
    from quadruped_gui.files.scenario import load_scenario
    from quadruped_gui.nlp import kernels
    from quadruped_gui.nlp.problem import SolveOptions
    from quadruped_gui.nlp.solve import solve
    kernels.activate()
    print(f"| example | transcription | iterations numpy / kernels | solve CPU s numpy / kernels (median of {repeats}) | saved s |")
    print("|---|---|---|---|---|")
    for ex in ("jump", "pace", "run", "trot_run", "walk"):
        scenario = load_scenario(ROOT / "examples" / f"{ex}.json")
        for tr in ("euler", "accurate"):
            cpu, its = {"numpy": [], "numba": []}, {}
            for rep in range(repeats):
                for path in ("numpy", "numba") if rep % 2 == 0 else ("numba", "numpy"):
                    os.environ["QUADRUPED_GUI_KERNELS"] = path
                    c0 = time.process_time()
                    r = solve(scenario, SolveOptions(transcription=tr))
                    cpu[path].append(time.process_time() - c0)
                    its[path] = r.iterations
            a, b = statistics.median(cpu["numpy"]), statistics.median(cpu["numba"])
            print(f"| {ex} | {tr} | {its['numpy']} / {its['numba']} | {a:.3f} / {b:.3f} | {a - b:.3f} |", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--example", default="pace")
    ap.add_argument("--save-objects", action="store_true")
    ap.add_argument("--savings", action="store_true")
    args = ap.parse_args(argv)
    if args.savings:
        savings(args.repeats)
        return 0
    if args.save_objects:
        save_objects()
        return 0
    modes = dict(MODES, **thread_modes(args.example))
    names = args.only or list(modes)
    if {"llvmlite", "cabi"} & set(names):  # written afresh: the kernels may have changed
        subprocess.run([sys.executable, __file__, "--save-objects"], check=True)
    times = {n: [] for n in names}
    for _ in range(args.repeats):  # interleaved: one of each per round
        for n in names:
            times[n].append(run(modes[n], ENV_SETTINGS if n == "env" else None))
    base = statistics.median(c for c, _ in times["base"]) if "base" in times else None
    build = statistics.median(c for c, _ in times["build"]) if "build" in times else None
    print(f"| row | CPU s (median of {args.repeats}) | wall s | CPU over base s |")
    print("|---|---|---|---|")
    for n in names:
        cpu = statistics.median(c for c, _ in times[n])
        wall = statistics.median(w for _, w in times[n])
        ref = build if n == "thread" else base
        over = f"{cpu - ref:+.3f}" + (" (over build)" if n == "thread" else "") if ref is not None and n not in ("base", "build") else ""
        print(f"| {n} | {cpu:.3f} | {wall:.3f} | {over} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
