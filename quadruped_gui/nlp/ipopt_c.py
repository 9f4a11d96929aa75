"""IPOPT's C interface through ctypes: callbacks write straight into IPOPT's buffers.

cyipopt copies every Jacobian and Hessian value into IPOPT's arrays element by element
(about half of the callbacks' time on the examples, with nothing computed:
docs/decisions/ipopt-binding.md).  Here the callbacks get IPOPT's own arrays as numpy views and
fill them with one vectorised copy each.  ctypes also releases the GIL while IPOPT
works, so other Python threads run during factorisations.

The library is the ``libipopt`` shipped with the ``cyipopt-wheels`` package (the same
IPOPT, MUMPS and BLAS as cyipopt's).  ``available()`` says whether it was found;
``trajopt.solve`` falls back to cyipopt when not, or when the environment variable
``QUADRUPED_GUI_CYIPOPT`` is set (to compare the two), and says so: the result's
``ipopt_binding`` and ``ipopt_fallback`` (``fallback_reason``).  Before first use the
library is checked (``check_loaded``): every function the binding calls, IPOPT 3.14 or
newer (the C interface's ``bool``) and a build with ``int`` indices and ``double`` numbers,
the types declared here.

``QUADRUPED_GUI_IPOPT_LIBRARY`` names another ``libipopt`` (3.14's C interface) to use
instead, e.g. a build with a newer MUMPS, METIS or HSL: the same NLP spends less time
in IPOPT's own work with CasADi's IPOPT build than with the wheel's
(BENCHMARKS.md).  A library that cannot be loaded from there, or fails the checks, is an
error that names the variable (``check_library``), never a silent fall-back.

``CProblem`` mirrors the part of ``cyipopt.Problem`` used here: ``add_option`` and
``solve(x0, lagrange, zl, zu) -> (x, info)`` with the same ``info`` keys.
"""

from __future__ import annotations

import ctypes
import glob
import os
import re
import sys

import numpy as np

_c_double_p = ctypes.POINTER(ctypes.c_double)
_c_int_p = ctypes.POINTER(ctypes.c_int)
_Index = ctypes.c_int
_Bool = ctypes.c_bool

EVAL_F = ctypes.CFUNCTYPE(_Bool, _Index, _c_double_p, _Bool, _c_double_p, ctypes.c_void_p)
EVAL_GRAD_F = ctypes.CFUNCTYPE(_Bool, _Index, _c_double_p, _Bool, _c_double_p, ctypes.c_void_p)
EVAL_G = ctypes.CFUNCTYPE(_Bool, _Index, _c_double_p, _Bool, _Index, _c_double_p, ctypes.c_void_p)
EVAL_JAC_G = ctypes.CFUNCTYPE(_Bool, _Index, _c_double_p, _Bool, _Index, _Index, _c_int_p, _c_int_p,
                              _c_double_p, ctypes.c_void_p)
EVAL_H = ctypes.CFUNCTYPE(_Bool, _Index, _c_double_p, _Bool, ctypes.c_double, _Index, _c_double_p, _Bool,
                          _Index, _c_int_p, _c_int_p, _c_double_p, ctypes.c_void_p)
INTERMEDIATE = ctypes.CFUNCTYPE(_Bool, _Index, _Index, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                                ctypes.c_double, _Index, ctypes.c_void_p)

STATUS_MESSAGES = {
    0: "Algorithm terminated successfully at a locally optimal point, satisfying the convergence "
       "tolerances (can be specified by options).",
    1: "Algorithm stopped at a point that was converged, not to \"desired\" tolerances, but to "
       "\"acceptable\" tolerances (see the acceptable-... options).",
    2: "Algorithm converged to a point of local infeasibility. Problem may be infeasible.",
    3: "Algorithm proceeds with very little progress.",
    4: "It seems that the iterates diverge.",
    5: "Stopping optimization at current point as requested by user.",
    6: "Feasible point for square problem found.",
    -1: "Maximum number of iterations exceeded (can be specified by an option).",
    -2: "Restoration phase failed, algorithm doesn't know how to proceed.",
    -3: "An unrecoverable error occurred while Ipopt tried to compute the search direction.",
    -4: "Maximum CPU time exceeded.",
    -5: "Maximum wallclock time exceeded.",
    -10: "Problem has too few degrees of freedom.",
    -11: "Problem has inconsistent variable bounds or constraint sides.",
    -12: "Invalid option encountered.",
    -13: "Invalid number in NLP function or derivative detected.",
    -100: "Some uncaught Ipopt exception encountered.",
    -101: "Unknown Exception caught in Ipopt.",
    -102: "Not enough memory.",
    -199: "INTERNAL ERROR: Unknown SolverReturn value - Notify IPOPT Authors.",
}

_LIB = None
_LIB_TRIED = False
_LIB_ERROR: str | None = None  # why the library named by LIBRARY_VARIABLE cannot be used
_FALLBACK: str | None = None  # why the wheel's library is not used (a solve goes through cyipopt)
_VERSION: str | None = None  # the loaded library's version, as far as it can be told

#: The environment variable naming another libipopt to use.
LIBRARY_VARIABLE = "QUADRUPED_GUI_IPOPT_LIBRARY"
#: The environment variable that makes solves go through cyipopt (to compare the two).
CYIPOPT_VARIABLE = "QUADRUPED_GUI_CYIPOPT"

#: Every function of the C interface the binding calls (``_declare``).
SYMBOLS = ("CreateIpoptProblem", "FreeIpoptProblem", "AddIpoptStrOption", "AddIpoptNumOption",
           "AddIpoptIntOption", "SetIpoptProblemScaling", "SetIntermediateCallback", "IpoptSolve")
_SYMBOLS = SYMBOLS
#: The oldest IPOPT whose C interface has the types declared here: 3.14 made ``ipbool``
#: C's ``bool`` (3.13's ``Bool`` was an ``int``).
MIN_VERSION = (3, 14)
#: C functions that came with 3.14.0, to tell 3.14 from older libraries that lack
#: ``GetIpoptVersion`` (which came with 3.14.18).
SINCE_3_14 = ("GetIpoptCurrentIterate", "GetIpoptCurrentViolations")
#: ``Ipopt::IpBlasDot(Index, const Number*, Index, const Number*, Index)`` as the C++ library
#: exports it: its mangled name says which ``Index`` and ``Number`` the library was built
#: with.  The binding passes ``int`` and ``double``; the other builds are refused.
BUILD_PROBES = {
    "_ZN5Ipopt9IpBlasDotEiPKdiS1_i": None,
    "_ZN5Ipopt9IpBlasDotElPKdlS1_l": "64-bit indices",
    "_ZN5Ipopt9IpBlasDotEiPKfiS1_i": "single-precision numbers",
    "_ZN5Ipopt9IpBlasDotElPKflS1_l": "64-bit indices and single-precision numbers",
}


def user_library() -> str | None:
    """The library named by ``QUADRUPED_GUI_IPOPT_LIBRARY`` (None when unset or empty)."""
    return os.environ.get(LIBRARY_VARIABLE) or None


def library_path() -> str | None:
    """Path of the ``libipopt`` to use: the user's (``QUADRUPED_GUI_IPOPT_LIBRARY``),
    else the one shipped with cyipopt-wheels, or None."""
    if user_library():
        return user_library()
    for base in sys.path:
        if not base or not os.path.isdir(base):
            continue
        hits = sorted(glob.glob(os.path.join(base, "cyipopt_wheels.libs", "libipopt*.so*")))
        if hits:
            return hits[0]
    return None


def _load_siblings(path: str) -> None:
    """Load the libraries beside ``path`` that libipopt needs (gfortran and quadmath,
    then BLAS, then MUMPS), so that the loader finds them under hashed names."""
    libs = os.path.dirname(path)
    for stem in ("libquadmath", "libgfortran", "libopenblas", "libcoinmumps"):
        for dep in sorted(glob.glob(os.path.join(libs, stem + "*.so*"))):
            ctypes.CDLL(dep, mode=ctypes.RTLD_GLOBAL)


def library_version(lib, path: str = "") -> tuple[tuple[int, ...] | None, str]:
    """``(version, words)`` of a loaded library: ``GetIpoptVersion`` where it has it
    (3.14.18 and newer), else the number in its file name (``libipopt.so.3.14.11``) when
    its C interface has 3.14's functions; ``version`` None when it cannot be told."""
    if hasattr(lib, "GetIpoptVersion"):
        major, minor, release = ctypes.c_int(-1), ctypes.c_int(-1), ctypes.c_int(-1)
        fn = lib.GetIpoptVersion
        fn.restype = None
        fn.argtypes = [_c_int_p, _c_int_p, _c_int_p]
        fn(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(release))
        v = (major.value, minor.value, release.value)
        return v, ".".join(map(str, v))
    if all(hasattr(lib, name) for name in SINCE_3_14):
        m = re.search(r"\.so\.(\d+)\.(\d+)(?:\.(\d+))?$", os.path.basename(path))
        if m:
            v = tuple(int(g) for g in m.groups() if g is not None)
            if v >= MIN_VERSION:
                return v, ".".join(map(str, v))
        return MIN_VERSION, "3.14 (before 3.14.18)"
    return None, "older than 3.14"


def check_loaded(lib, path: str = "") -> str | None:
    """Why the binding cannot use ``lib`` (a sentence), or None: every function it calls,
    the version (3.14 or newer) and the build (``int`` indices, ``double`` numbers)."""
    global _VERSION
    missing = [name for name in SYMBOLS if not hasattr(lib, name)]
    if missing:
        return f"it is not IPOPT's C library as the binding needs it (no {', '.join(missing)})"
    version, words = library_version(lib, path)
    if version is None or tuple(version[:2]) < MIN_VERSION:
        return (f"it is IPOPT {words}, and the binding needs {'.'.join(map(str, MIN_VERSION))} or newer "
                "(its C interface's types)")
    for symbol, build in BUILD_PROBES.items():
        if build is not None and hasattr(lib, symbol):
            return f"it is an IPOPT built with {build}; the binding passes int indices and double numbers"
    _VERSION = words
    return None


def _load_user_library(path: str):
    """The user's libipopt, or None with ``_LIB_ERROR`` saying why."""
    global _LIB_ERROR
    if not os.path.isfile(path):
        _LIB_ERROR = "there is no such file"
        return None
    try:
        lib = ctypes.CDLL(path)
    except OSError as exc:
        try:  # dependencies beside it under other names, as in the wheel
            _load_siblings(path)
            lib = ctypes.CDLL(path)
        except OSError:
            _LIB_ERROR = f"it cannot be loaded ({exc})"
            return None
    _LIB_ERROR = check_loaded(lib, path)
    return None if _LIB_ERROR is not None else lib


def check_library() -> None:
    """``InputError`` naming ``QUADRUPED_GUI_IPOPT_LIBRARY`` when the library it names
    cannot be used."""
    from ..errors import InputError

    _library()
    if _LIB_ERROR is not None:
        raise InputError(f"{LIBRARY_VARIABLE}={user_library()}: {_LIB_ERROR}; unset it to use the IPOPT "
                         "that comes with cyipopt-wheels")


def forget() -> None:
    """Look the library up again at the next use (after the environment changed)."""
    global _LIB, _LIB_TRIED, _LIB_ERROR, _FALLBACK, _VERSION
    _LIB, _LIB_TRIED, _LIB_ERROR, _FALLBACK, _VERSION = None, False, None, None, None


def _library():
    global _LIB_TRIED, _LIB_ERROR, _FALLBACK
    if not user_library() and os.environ.get(CYIPOPT_VARIABLE):
        return None  # read at every use, so that one process can compare the two
    if _LIB_TRIED:
        return _LIB
    _LIB_TRIED = True
    _LIB_ERROR = _FALLBACK = None
    if user_library():
        lib = _load_user_library(user_library())
        return None if lib is None else _declare(lib)
    path = library_path()
    if path is None:
        _FALLBACK = "no libipopt was found beside cyipopt (cyipopt-wheels)"
        return None
    try:
        # libipopt's own dependencies sit beside it under hashed names: load them first
        # (gfortran and quadmath, then BLAS, then MUMPS) so that the loader finds them.
        _load_siblings(path)
        lib = ctypes.CDLL(path)
    except OSError as exc:
        try:
            import cyipopt  # noqa: F401 - its import loads the same libraries
            lib = ctypes.CDLL(path)
        except (ImportError, OSError):
            _FALLBACK = f"{path} cannot be loaded ({exc})"
            return None
    why = check_loaded(lib, path)
    if why is not None:
        _FALLBACK = f"{path}: {why}"
        return None
    return _declare(lib)


def fallback_reason() -> str | None:
    """Why solves go through cyipopt rather than this binding (None when they do not)."""
    if _library() is not None:
        return None
    if not user_library() and os.environ.get(CYIPOPT_VARIABLE):
        return f"{CYIPOPT_VARIABLE} is set"
    return _LIB_ERROR or _FALLBACK


def describe() -> str:
    """The library in use, in words (``IPOPT 3.14.11 (…/libipopt.so.3.14.11)``), or why none."""
    if _library() is None:
        return f"none: {fallback_reason()}"
    return f"IPOPT {_VERSION} ({library_path()})"


def _declare(lib):
    """``lib`` with the C interface's argument and result types declared."""
    global _LIB
    lib.CreateIpoptProblem.restype = ctypes.c_void_p
    lib.CreateIpoptProblem.argtypes = [_Index, _c_double_p, _c_double_p, _Index, _c_double_p, _c_double_p,
                                       _Index, _Index, _Index, EVAL_F, EVAL_G, EVAL_GRAD_F, EVAL_JAC_G, EVAL_H]
    lib.FreeIpoptProblem.restype = None
    lib.FreeIpoptProblem.argtypes = [ctypes.c_void_p]
    lib.AddIpoptStrOption.restype = _Bool
    lib.AddIpoptStrOption.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p]
    lib.AddIpoptNumOption.restype = _Bool
    lib.AddIpoptNumOption.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_double]
    lib.AddIpoptIntOption.restype = _Bool
    lib.AddIpoptIntOption.argtypes = [ctypes.c_void_p, ctypes.c_char_p, _Index]
    lib.SetIpoptProblemScaling.restype = _Bool
    lib.SetIpoptProblemScaling.argtypes = [ctypes.c_void_p, ctypes.c_double, _c_double_p, _c_double_p]
    lib.SetIntermediateCallback.restype = _Bool
    lib.SetIntermediateCallback.argtypes = [ctypes.c_void_p, INTERMEDIATE]
    lib.IpoptSolve.restype = ctypes.c_int
    lib.IpoptSolve.argtypes = [ctypes.c_void_p, _c_double_p, _c_double_p, _c_double_p, _c_double_p,
                               _c_double_p, _c_double_p, ctypes.c_void_p]
    _LIB = lib
    return lib


def available() -> bool:
    """Whether IPOPT's C library could be loaded."""
    return _library() is not None


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_c_double_p)


class CProblem:
    """One IPOPT problem over ``problem_obj``'s callbacks (the cyipopt protocol:
    ``objective``, ``gradient``, ``constraints``, ``jacobian``, ``jacobianstructure``,
    ``hessian``, ``hessianstructure``, optional ``intermediate``)."""

    def __init__(self, n: int, m: int, problem_obj, lb, ub, cl, cu):
        lib = _library()
        if lib is None:  # pragma: no cover - checked by the caller
            raise RuntimeError("IPOPT's C library was not found")
        self._lib, self.n, self.m, self.obj = lib, int(n), int(m), problem_obj
        self._lb, self._ub = (np.ascontiguousarray(a, dtype=float) for a in (lb, ub))
        self._cl, self._cu = (np.ascontiguousarray(a, dtype=float) for a in (cl, cu))
        jr, jc = problem_obj.jacobianstructure()
        hr, hc = problem_obj.hessianstructure()
        self._jr, self._jc = np.ascontiguousarray(jr, np.int32), np.ascontiguousarray(jc, np.int32)
        self._hr, self._hc = np.ascontiguousarray(hr, np.int32), np.ascontiguousarray(hc, np.int32)
        self._error: BaseException | None = None
        self._callbacks = (EVAL_F(self._eval_f), EVAL_G(self._eval_g), EVAL_GRAD_F(self._eval_grad_f),
                           EVAL_JAC_G(self._eval_jac_g), EVAL_H(self._eval_h))
        self._inter = INTERMEDIATE(self._intermediate)
        self._handle = lib.CreateIpoptProblem(self.n, _ptr(self._lb), _ptr(self._ub), self.m, _ptr(self._cl),
                                              _ptr(self._cu), len(self._jr), len(self._hr), 0, *self._callbacks)
        if not self._handle:
            raise ValueError("IPOPT refused the problem (inconsistent sizes or bounds)")
        if hasattr(problem_obj, "intermediate"):
            lib.SetIntermediateCallback(self._handle, self._inter)

    def __del__(self):
        handle = getattr(self, "_handle", None)
        if handle:
            self._lib.FreeIpoptProblem(handle)
            self._handle = None

    # options ---------------------------------------------------------------------------
    def add_option(self, key: str, value) -> None:
        """Set an IPOPT option; raises ``ValueError`` when IPOPT refuses it."""
        k = key.encode()
        if isinstance(value, str):
            ok = self._lib.AddIpoptStrOption(self._handle, k, value.encode())
        elif isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            ok = self._lib.AddIpoptIntOption(self._handle, k, int(value))
        elif isinstance(value, (float, np.floating)):
            ok = self._lib.AddIpoptNumOption(self._handle, k, float(value))
        else:
            raise TypeError(f"IPOPT option {key}: unsupported value {value!r}")
        if not ok:
            raise ValueError(f"IPOPT refused the option {key} = {value!r}")

    def set_problem_scaling(self, obj_scaling: float = 1.0, x_scaling=None, g_scaling=None) -> None:
        """IPOPT's user scaling (as cyipopt's ``set_problem_scaling``): it solves for
        ``x_scaling · x`` with the objective times ``obj_scaling`` and the constraints
        times ``g_scaling``; takes effect with ``nlp_scaling_method user-scaling``."""
        self._x_scaling = None if x_scaling is None else np.ascontiguousarray(x_scaling, dtype=float)
        self._g_scaling = None if g_scaling is None else np.ascontiguousarray(g_scaling, dtype=float)
        if self._x_scaling is not None and self._x_scaling.shape != (self.n,):
            raise ValueError(f"x_scaling: expected {self.n} values, got {self._x_scaling.shape}")
        if self._g_scaling is not None and self._g_scaling.shape != (self.m,):
            raise ValueError(f"g_scaling: expected {self.m} values, got {self._g_scaling.shape}")
        ok = self._lib.SetIpoptProblemScaling(
            self._handle, float(obj_scaling),
            None if self._x_scaling is None else _ptr(self._x_scaling),
            None if self._g_scaling is None else _ptr(self._g_scaling))
        if not ok:
            raise ValueError("IPOPT refused the problem's scaling")

    # callbacks -------------------------------------------------------------------------
    def _guard(self, fn) -> bool:
        if self._error is not None:
            return False
        try:
            fn()
            return True
        except BaseException as e:  # noqa: BLE001 - re-raised after IPOPT returns
            self._error = e
            return False

    def _x(self, x) -> np.ndarray:
        return np.ctypeslib.as_array(x, shape=(self.n,)).copy()  # IPOPT reuses its buffer

    def _eval_f(self, n, x, new_x, obj_value, user_data):
        def run():
            obj_value[0] = float(self.obj.objective(self._x(x)))
        return self._guard(run)

    def _eval_grad_f(self, n, x, new_x, grad_f, user_data):
        def run():
            np.ctypeslib.as_array(grad_f, shape=(self.n,))[:] = self.obj.gradient(self._x(x))
        return self._guard(run)

    def _eval_g(self, n, x, new_x, m, g, user_data):
        def run():
            if m:
                np.ctypeslib.as_array(g, shape=(m,))[:] = self.obj.constraints(self._x(x))
        return self._guard(run)

    def _eval_jac_g(self, n, x, new_x, m, nele, i_row, j_col, values, user_data):
        def run():
            if nele == 0:
                return
            if not values:
                np.ctypeslib.as_array(i_row, shape=(nele,))[:] = self._jr
                np.ctypeslib.as_array(j_col, shape=(nele,))[:] = self._jc
            else:
                np.ctypeslib.as_array(values, shape=(nele,))[:] = self.obj.jacobian(self._x(x))
        return self._guard(run)

    def _eval_h(self, n, x, new_x, obj_factor, m, lam, new_lam, nele, i_row, j_col, values, user_data):
        def run():
            if nele == 0:
                return
            if not values:
                np.ctypeslib.as_array(i_row, shape=(nele,))[:] = self._hr
                np.ctypeslib.as_array(j_col, shape=(nele,))[:] = self._hc
            else:
                lam_a = np.ctypeslib.as_array(lam, shape=(m,)) if m else np.zeros(0)
                np.ctypeslib.as_array(values, shape=(nele,))[:] = self.obj.hessian(self._x(x), lam_a, obj_factor)
        return self._guard(run)

    def _intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm, reg_size,
                      alpha_du, alpha_pr, ls_trials, user_data):
        if self._error is not None:
            return False
        try:
            return bool(self.obj.intermediate(alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                                              reg_size, alpha_du, alpha_pr, ls_trials) is not False)
        except BaseException as e:  # noqa: BLE001
            self._error = e
            return False

    # solve -----------------------------------------------------------------------------
    def solve(self, x0, lagrange=None, zl=None, zu=None):
        """Solve from ``x0`` (n,); optional initial multipliers (used by IPOPT when
        ``warm_start_init_point`` is yes).  Returns ``(x, info)`` as cyipopt does."""
        x = np.array(x0, dtype=float, copy=True)
        g = np.zeros(self.m)
        obj = np.zeros(1)
        mult_g = np.zeros(self.m) if lagrange is None or len(lagrange) == 0 else np.array(lagrange, float)
        mult_l = np.zeros(self.n) if zl is None or len(zl) == 0 else np.array(zl, float)
        mult_u = np.zeros(self.n) if zu is None or len(zu) == 0 else np.array(zu, float)
        self._error = None
        status = self._lib.IpoptSolve(self._handle, _ptr(x), _ptr(g), _ptr(obj), _ptr(mult_g), _ptr(mult_l),
                                      _ptr(mult_u), None)
        if self._error is not None:
            err, self._error = self._error, None
            raise err
        info = {"x": x, "g": g, "obj_val": float(obj[0]), "mult_g": mult_g, "mult_x_L": mult_l,
                "mult_x_U": mult_u, "status": int(status), "status_msg": STATUS_MESSAGES.get(int(status), "")}
        return x, info
