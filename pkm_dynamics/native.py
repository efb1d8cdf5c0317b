"""ctypes binding of a model's compiled C evaluator (see generator/csource.py).

Status codes of ``pkm_evaluate`` become the package's exceptions here, with the leg and the
residual or condition number in the message.
"""

import ctypes
from pathlib import Path

import numpy as np

from .errors import IKError, SingularityError, StateError

_DP = ctypes.POINTER(ctypes.c_double)
_LIBS = {}


def load_library(folder, lib_info):
    """The CDLL of an artifact, or None if it has no usable compiled library."""
    if not lib_info or not lib_info.get("available"):
        return None
    path = Path(folder) / lib_info["file"]
    key = (str(path), lib_info["sha256"])
    if key in _LIBS:
        return _LIBS[key]
    from .artifact import load_verified_library

    lib = load_verified_library(folder, lib_info)       # checked bytes only, confined to the folder
    lib.pkm_evaluate.restype = ctypes.c_int
    lib.pkm_evaluate.argtypes = [_DP] * 8
    lib.pkm_evaluate_batch.restype = ctypes.c_int
    lib.pkm_evaluate_batch.argtypes = [ctypes.c_int, _DP, _DP, _DP, _DP, _DP, _DP, _DP,
                                       ctypes.POINTER(ctypes.c_int), _DP]
    _LIBS[key] = lib
    return lib


class NativeEvaluator:
    def __init__(self, lib, params, legs, options, dof, n_legs, n_t):
        self.lib = lib
        self.dof, self.n_legs, self.n_t = dof, n_legs, n_t
        self.n_out = 2 * dof + 3 * n_legs * n_t + dof * dof
        self._p = (ctypes.c_double * len(params))(*params)
        geom = []
        for leg in legs:
            geom += list(np.ravel(leg.base_rotation)) + list(leg.base_position) + list(leg.coupling)
        self._g = (ctypes.c_double * len(geom))(*[float(v) for v in geom])
        self._opts = (ctypes.c_double * 5)(*options)
        self._x = (ctypes.c_double * 21)()
        self._pos = (ctypes.c_double * 3)()
        self._q = (ctypes.c_double * (n_legs * n_t))()
        self._out = (ctypes.c_double * self.n_out)()
        self._info = (ctypes.c_double * 2)()

    def evaluate(self, x, pos, q_legs):
        """One state: x (21 floats), pos (3), warm start q_legs -> (out array, new q_legs)."""
        self._x[:] = x
        self._pos[:] = pos
        self._q[:] = [v for q in q_legs for v in q]
        status = self.lib.pkm_evaluate(self._x, self._pos, self._q, self._p, self._g, self._opts, self._out,
                                       self._info)
        if status:
            raise_status(status, self._info[0], self._info[1])
        nt = self.n_t
        flat = self._q[:]
        return np.frombuffer(self._out, dtype=float).copy(), [flat[i * nt:(i + 1) * nt] for i in range(self.n_legs)]

    def evaluate_batch(self, x, pos, q_legs):
        """N states (x: (N, 21), pos: (N, 3)), each warm-started from the previous one."""
        n = x.shape[0]
        x = np.ascontiguousarray(x, dtype=float)
        pos = np.ascontiguousarray(pos, dtype=float)
        q = np.array([v for qq in q_legs for v in qq], dtype=float)
        out = np.empty((n, self.n_out))
        status = np.zeros(n, dtype=np.intc)
        info = np.zeros((n, 2))
        failures = self.lib.pkm_evaluate_batch(n, x.ctypes.data_as(_DP), pos.ctypes.data_as(_DP), q.ctypes.data_as(_DP),
                                               self._p, self._g, self._opts, out.ctypes.data_as(_DP),
                                               status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                                               info.ctypes.data_as(_DP))
        if failures:
            k = int(np.flatnonzero(status)[0])
            raise_status(int(status[k]), info[k, 0], info[k, 1], state=k)
        nt = self.n_t
        return out, [q[i * nt:(i + 1) * nt].tolist() for i in range(self.n_legs)]


def raise_status(status, leg, value, state=None):
    where = "" if state is None else f"state {state}: "
    leg_txt = f"leg {int(leg) + 1}: " if leg >= 0 else ""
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
    raise StateError(f"{where}the model produced a non-finite result")
