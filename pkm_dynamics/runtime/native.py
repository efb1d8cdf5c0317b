"""ctypes binding of a model's compiled C evaluator (see generator/csource.py).

The evaluator object is immutable after construction and shared by every thread using the model:
it holds the parameter vector, the geometry vector G and the options. Everything a call writes
(inputs, warm start, outputs, info) is in a :class:`Workspace`, one per ``Data``. Status codes of
``pkm_evaluate`` become the package's exceptions here, with the leg and the residual, condition
number, assembly-mode bits or joint limit in the message.

Loading never silently drops to the NumPy fallback: :func:`load_library` returns the library or
the reason why not (no compiler, build failed, stale evaluator, ...). A library missing from the
artifact (or never built because no compiler was there at generation time) is rebuilt from the
artifact's C source, but only if that source matches the checksum recorded in model.json; a
library that does not match its own checksum is refused (edited or damaged), never rebuilt.
"""

import ctypes
import hashlib
import math
from pathlib import Path
import shutil
import struct
import tempfile
import threading

import numpy as np

from pkm_dynamics.artifact.c_kernel import geometry_size, TORSION_OUTPUTS, TORSION_STATUS
from pkm_dynamics.artifact.compiler import C_FILE, compile_library, EVALUATOR_VERSION, find_compiler
from pkm_dynamics.artifact.format import load_verified_library
from pkm_dynamics.core.errors import IKError, OutsideLimitsError, SingularityError, StateError
from pkm_dynamics.kinematics.tool_axis import closure_message, torsion_singular_message

_DP = ctypes.POINTER(ctypes.c_double)
_LIBS = {}
_LIBS_LOCK = threading.Lock()
NINFO = 5     # generator/c_kernel.py NINFO (layout_mismatch compares them)


class FallbackWarning(RuntimeWarning):
    """A model runs on the NumPy fallback although the C evaluator was allowed (the reason says why)."""


def load_library(folder, lib_info):
    """(CDLL, None) of an artifact's compiled evaluator, or (None, reason) if there is none usable."""
    lib_info = lib_info if isinstance(lib_info, dict) else {}
    folder = Path(folder)
    with _LIBS_LOCK:
        if lib_info.get("available") and (folder / str(lib_info.get("file", ""))).is_file():
            key = (str(folder / lib_info["file"]), lib_info.get("sha256"))
            if key in _LIBS:
                return _LIBS[key], None
            # checked bytes only, confined to the folder; a mismatch is an ArtifactError, never rebuilt
            return _bind(load_verified_library(folder, lib_info), key), None
        return _rebuild(folder, lib_info)


def _rebuild(folder, lib_info):
    """Build the evaluator from the artifact's verified C source into a private temporary folder."""
    why = "the compiled library is missing" if lib_info.get("available") else (
        f"it was not built at generation ({lib_info.get('reason', 'unknown reason')})")
    if not find_compiler():
        return None, f"no C compiler (gcc/cc on PATH or $CC) to build the C evaluator ({why})"
    want = lib_info.get("source_sha256")
    try:
        source = (folder / C_FILE).read_bytes()
    except OSError:
        return None, f"cannot rebuild the C evaluator: {C_FILE} is missing ({why}); regenerate the model"
    if not want or hashlib.sha256(source).hexdigest() != want:
        return None, (f"cannot rebuild the C evaluator: {C_FILE} has no matching checksum in model.json ({why}); "
                      "regenerate the model")
    key = (str(folder), want)
    if key in _LIBS:
        return _LIBS[key], None
    tmp = Path(tempfile.mkdtemp(prefix="pkm_dynamics_so_"))
    try:
        (tmp / C_FILE).write_bytes(source)
        built = compile_library(tmp)
        if not built.get("available"):
            return None, built.get("reason", "build failed")
        lib, reason = _open(tmp / built["file"], key[1], key)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)   # the loaded mapping stays valid
    return lib, reason


def _open(path, sha, key=None):
    key = key or (str(path), sha)
    if key in _LIBS:
        return _LIBS[key], None
    try:
        lib = ctypes.CDLL(str(path))     # built just now by this process from the verified C source
    except OSError as exc:
        return None, f"the C library does not load ({exc})"
    return _bind(lib, key), None


def _bind(lib, key):
    """Declare the evaluator's signatures on ``lib`` and remember it under ``key``."""
    lib.pkm_evaluate.restype = ctypes.c_int
    lib.pkm_evaluate.argtypes = [_DP] * 8
    if hasattr(lib, "pkm_evaluate_packed"):     # absent in a stale library (layout_mismatch says so)
        # no argtypes: its one argument is always a Workspace's own (c_void_p * 8) array, which
        # ctypes passes by reference; declaring it would convert it on every call (~0.3 µs)
        lib.pkm_evaluate_packed.restype = ctypes.c_int
    if hasattr(lib, "pkm_home"):                # absent in a stale library (layout_mismatch says so)
        lib.pkm_home.restype = ctypes.c_int
        lib.pkm_home.argtypes = [_DP] * 7
    lib.pkm_evaluate_batch.restype = ctypes.c_int
    lib.pkm_evaluate_batch.argtypes = [ctypes.c_int, _DP, _DP, _DP, _DP, _DP, _DP, _DP,
                                       ctypes.POINTER(ctypes.c_int), _DP]
    _LIBS[key] = lib
    return lib


def layout_mismatch(lib, n_out, g_size):
    """None if the library's pkm_layout matches what this runtime passes, else the reason."""
    dims = (ctypes.c_int * 8)()
    try:
        lib.pkm_layout(dims)
    except AttributeError:
        return "stale C evaluator (no pkm_layout); regenerate the model"
    if (dims[3], dims[4], dims[5]) != (n_out, g_size, NINFO):
        return (f"stale C evaluator (out/geometry/info sizes {dims[3]}/{dims[4]}/{dims[5]}, this runtime passes "
                f"{n_out}/{g_size}/{NINFO}); regenerate the model")
    if dims[6] != EVALUATOR_VERSION or not (hasattr(lib, "pkm_evaluate_packed") and hasattr(lib, "pkm_home")):
        return (f"stale C evaluator (version {dims[6]}, this runtime needs {EVALUATOR_VERSION} with "
                "pkm_evaluate_packed and pkm_home); regenerate the model")
    return None


def geometry_vector(solvers, n_t, weights=(), leg=0):
    """G of generator/c_kernel.py from the legs' solvers: per leg R_A, a, p_K; the leg joints' MDH rows,
    universal-pair flags, limits, the home solution, the home branch signatures and cos/sin of the
    rows' gamma and alpha (G_TRIG: math.cos/sin are the C library's, so the same numbers as
    pkm_core_pack_trig). Solvers without a home (before :func:`solve_home`, which writes it) give
    zeros there. ``weights``: a redundant model's actuator weights (G_WEIGHTS, last), else ().
    ``leg``: the solver whose chain rows, pairs and limits go in (every leg's in a symmetric PKM)."""
    g = []
    for s in solvers:
        g += [v for row in s.base_rotation for v in row] + s.base_position + s.coupling
    first = solvers[leg]
    for row in first.chain:
        g += [row[k] for k in ("gamma", "b", "alpha", "d", "theta", "r")]
    g += [1.0 if k in first.pairs else 0.0 for k in range(n_t)]
    for lim in first.limits:
        g += list(lim) if lim is not None else [-math.inf, math.inf]
    for s in solvers:
        g += s.home if s.home is not None else [0.0] * n_t
    g += [float(s.branch) if s.branch is not None else 0.0 for s in solvers]
    for row in first.chain:
        g += [math.cos(row["gamma"]), math.sin(row["gamma"]), math.cos(row["alpha"]), math.sin(row["alpha"])]
    return [float(v) for v in g] + [float(w) for w in weights]


def asymmetric_geometry_vector(solvers, n_t):
    """G of an asymmetric PKM (artifact/c_kernel.py, pkm_asym.c): per leg i its view, the
    :func:`geometry_vector` with leg i's chain rows, pairs and limits, then i (G_LEG)."""
    return [v for i in range(len(solvers)) for v in geometry_vector(solvers, n_t, leg=i) + [float(i)]]


def frame_geometry_vector(solvers, n_t, leg=0):
    """G of full-frame legs (artifact/c_kernel.py, pkm_frame.c) from their FullFrameLegSolvers: per leg
    R_A, a, p_K; all chain rows, universal-pair flags, the leg joints' limits, the home solution,
    the home branch signatures, cos/sin of gamma and alpha, per leg R_C, elbow and triple flags.
    ``leg``: the solver whose chain rows, flags and limits go in (every leg's in a symmetric PKM)."""
    first = solvers[leg]
    n_q = first.n_joints
    g = []
    for s in solvers:
        g += [v for row in s.base_rotation for v in row] + list(s.base_position) + list(s.coupling)
    for row in first.chain:
        g += [row[k] for k in ("gamma", "b", "alpha", "d", "theta", "r")]
    g += [1.0 if k in first.pairs else 0.0 for k in range(n_q)]
    for lim in list(first.limits)[:n_t]:
        g += list(lim) if lim is not None else [-math.inf, math.inf]
    for s in solvers:
        g += list(s.home) if s.home is not None else [0.0] * n_q
    g += [float(s.branch) if s.branch is not None else 0.0 for s in solvers]
    for row in first.chain:
        g += [math.cos(row["gamma"]), math.sin(row["gamma"]), math.cos(row["alpha"]), math.sin(row["alpha"])]
    for s in solvers:
        g += [v for row in s.rc for v in row]
    g += [1.0 if k in first.elbows else 0.0 for k in range(n_q)]
    g += [1.0 if k in first.triples else 0.0 for k in range(n_q)]
    return [float(v) for v in g]


def asymmetric_frame_geometry_vector(solvers, n_t):
    """G of an asymmetric PKM with full-frame legs (pkm_asym_frame.c): per leg i its view, the
    :func:`frame_geometry_vector` with leg i's chain rows, flags and limits, then i (G_LEG)."""
    return [v for i in range(len(solvers)) for v in frame_geometry_vector(solvers, n_t, leg=i) + [float(i)]]


def solve_home(lib, params, geometry, options, rotation, position, seeds, branch_at=None):
    """The home assembly mode by the library's pkm_home (the kernel's pkm_core_home: Newton from the
    seeds per leg, any leg condition, the plane check, then the limits) on a copy of ``geometry``
    (a :func:`geometry_vector`). Returns (status, info, G with the home solution, the branch
    signatures and G_TRIG written, home solution per leg, branch signature per leg); a status other
    than 0 is pkm_evaluate's (:func:`raise_status` turns it into the exception). ``branch_at``: where
    G holds the legs' branch signatures, the first of NLEGS in a row or one index per leg (None:
    G_BRANCH of :func:`geometry_vector`)."""
    n_legs, n_t = len(seeds), len(seeds[0])
    x = (ctypes.c_double * 9)(*[float(v) for row in rotation for v in row])
    pos = (ctypes.c_double * 3)(*[float(v) for v in position])
    qq = (ctypes.c_double * (n_legs * n_t))(*[float(v) for q in seeds for v in q])
    g = (ctypes.c_double * len(geometry))(*geometry)
    info = (ctypes.c_double * NINFO)()
    status = lib.pkm_home(x, pos, qq, (ctypes.c_double * len(params))(*params), g, (ctypes.c_double * 5)(*options),
                          info)
    flat = qq[:]
    if branch_at is None:
        branch_at = geometry_size(n_legs, n_t) - 4 * n_t - n_legs      # G_BRANCH = G_TRIG - NLEGS (c_kernel.py)
    where = range(branch_at, branch_at + n_legs) if isinstance(branch_at, int) else branch_at
    return (status, info, g, [flat[i * n_t:(i + 1) * n_t] for i in range(n_legs)], [int(g[k]) for k in where])


# pack_state(ws.state, 0, *x, *pos): the 21 + 3 input numbers of one call (twice as fast as slices)
pack_state = struct.Struct("24d").pack_into


class Workspace:
    """The per-caller buffers of one evaluator (inputs, warm start, outputs, info).

    ``args``: the addresses of the eight pkm_evaluate arguments (these buffers and the evaluator's
    P, G, options, all kept alive by this object) for pkm_evaluate_packed, one converted argument
    per call instead of eight. ``x`` and ``pos`` are views of one buffer ``state`` (x then pos), so
    that :data:`pack_state` fills both in one go.
    """

    def __init__(self, evaluator, home):
        self.state = (ctypes.c_double * 24)()
        self.x = (ctypes.c_double * 21).from_buffer(self.state)
        self.pos = (ctypes.c_double * 3).from_buffer(self.state, 21 * ctypes.sizeof(ctypes.c_double))
        tail = evaluator.closed_rotation      # 3T2R: the warm start's last closed orientation after the legs
        warm = [v for q in home for v in q] + list(tail)
        self.q = (ctypes.c_double * len(warm))(*warm)
        self.out = (ctypes.c_double * evaluator.n_out)()
        self.info = (ctypes.c_double * NINFO)()
        self.out_array = np.frombuffer(self.out, dtype=float)     # a view, no copy
        self._buffers = (self.x, self.pos, self.q, evaluator._parameter_array, evaluator._g, evaluator._opts,
                         self.out, self.info)
        self.args = (ctypes.c_void_p * 8)(*[ctypes.addressof(b) for b in self._buffers])


class NativeEvaluator:
    """Immutable handle on the C evaluator of one model with one set of values. ``geometry``: G as a
    list, or the array :func:`solve_home` wrote (taken over, not copied). ``n_q``: the joints per leg
    of the warm start (all chain joints of full-frame legs; None: ``n_t``). ``closed_rotation``: a
    3T2R platform's closed home orientation (3 x 3; pkm_torsion.c, which keeps the last closed
    orientation after the legs in the warm start and appends c_kernel.TORSION_OUTPUTS to out), or None."""

    def __init__(self, lib, params, geometry, options, dof, n_legs, n_t, solvers, n_q=None, n_actuators=None,
                 closed_rotation=None):
        self.lib = lib
        self.dof, self.n_legs, self.n_t = dof, n_legs, n_t
        self.n_q = n_t if n_q is None else n_q
        n_a = dof if n_actuators is None else n_actuators
        self.closed_rotation = () if closed_rotation is None else tuple(float(v) for r in closed_rotation for v in r)
        self.n_out = 3 * n_a + dof + 3 * n_legs * n_t + n_a * dof + (TORSION_OUTPUTS if self.closed_rotation else 0)
        self.solvers = solvers
        self._parameter_array = (ctypes.c_double * len(params))(*params)
        self._g = geometry if isinstance(geometry, ctypes.Array) else (ctypes.c_double * len(geometry))(*geometry)
        self._opts = (ctypes.c_double * 5)(*options)
        self._call = lib.pkm_evaluate_packed

    def workspace(self, home):
        """Fresh per-caller buffers, warm start at ``home`` (list per leg)."""
        return Workspace(self, home)

    def evaluate(self, ws):
        """One state from ``ws.x`` (R row-major, v, w, a, dw) and ``ws.pos``; results in ``ws.out``,
        warm start ``ws.q`` updated on success only."""
        status = self._call(ws.args)
        if status:
            raise_status(status, ws.info, self.solvers)

    def evaluate_batch(self, x, pos, q_legs, rotation=None):
        """N states (x: (N, 21), pos: (N, 3)), each warm-started from the previous one: (out, the last
        state's legs), and for a 3T2R platform (``rotation``: the warm start's closed orientation) also
        the last closed orientation (3 x 3)."""
        n = x.shape[0]
        x = np.ascontiguousarray(x, dtype=float)
        pos = np.ascontiguousarray(pos, dtype=float)
        tail = [] if rotation is None else np.asarray(rotation, float).ravel().tolist()
        q = np.array([v for qq in q_legs for v in qq] + tail, dtype=float)
        out = np.empty((n, self.n_out))
        status = np.zeros(n, dtype=np.intc)
        info = np.zeros((n, NINFO))
        failures = self.lib.pkm_evaluate_batch(n, x.ctypes.data_as(_DP), pos.ctypes.data_as(_DP), q.ctypes.data_as(_DP),
                                               self._parameter_array, self._g, self._opts, out.ctypes.data_as(_DP),
                                               status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                                               info.ctypes.data_as(_DP))
        if failures:
            k = int(np.flatnonzero(status)[0])
            raise_status(int(status[k]), info[k], self.solvers, state=k)
        nq = self.n_q
        legs = [q[i * nq:(i + 1) * nq].tolist() for i in range(self.n_legs)]
        return (out, legs) if rotation is None else (out, legs, q[self.n_legs * nq:].reshape(3, 3))


def raise_status(status, info, solvers, state=None):
    where = "" if state is None else f"state {state}: "
    leg, value = int(info[0]), float(info[1])
    leg_txt = f"leg {leg + 1}: " if leg >= 0 else ""
    if status == 1:
        raise IKError(f"{where}{leg_txt}inverse kinematics did not converge (residual {value:.3g} m): pose outside "
                      "the workspace or at a leg singularity")
    if status == 2:
        raise IKError(f"{where}{leg_txt}the coupling point cannot reach the pose (residual {value:.3g} m in a "
                      "direction the leg cannot move)")
    if status == 3:
        raise SingularityError(f"{where}{leg_txt}leg Jacobian is singular or ill-conditioned (condition {value:.3g})")
    if status == 4:
        raise SingularityError(f"{where}inverse Jacobian J_s^qa is singular or ill-conditioned (condition "
                               f"{value:.3g}): parallel singularity")
    if status == 6:
        raise IKError(where + solvers[leg].mode_message(int(value)))
    if status == 7:
        raise OutsideLimitsError(solvers[leg].limit_message(int(info[2]), value, state))
    if status == TORSION_STATUS["TORSION_NOT_CONVERGED"]:
        raise IKError(where + closure_message(value))
    if status == TORSION_STATUS["TORSION_SINGULAR"]:
        raise IKError(where + torsion_singular_message(value))
    if leg >= 0:
        raise StateError(f"{where}{leg_txt}non-finite intermediate result (inverse kinematics residual): an input "
                         "is too large")
    raise StateError(f"{where}{NON_FINITE}")


NON_FINITE = "the model produced a non-finite result (an input is too large)"
