"""The per-caller workspace of a Model (Pinocchio's Data) and the per-thread default one.

A :class:`Data` holds everything an evaluation writes: the IK warm start (the last good solution,
never one of another assembly mode or of a refused state) and every scratch buffer, including the
C evaluator's input and output buffers. A Model holds none of it, so one Model serves any number
of threads, each with its own Data.

The calls without ``data`` use :func:`default_data`: the calling thread's own Data of that model,
created on first use and dropped with the thread or the model. Two threads on the default path
therefore never share a warm start or a buffer: each gets exactly what it would get alone. The
registry lives here, outside the Model (a ``threading.local`` holding a weak-keyed table), so the
Model stays immutable.
"""

import threading
import weakref

import numpy as np


class Data:
    """Per-caller workspace of one Model: the IK warm start and every scratch buffer.

    ``q``: the warm start, the leg joints of the last good solution (a list per leg, rad or m).
    ``reset()`` goes back to the home solution. ``out``: the flat result of the last stream call
    (layout ``model.out_layout``). A Data belongs to the model that created it (the same values);
    use one per thread or stream.
    """

    def __init__(self, model):
        self.home = [list(q) for q in model._home_solution]
        self._nt = model.definition.n_chain_joints       # the joints per leg of the warm start
        self._n_q = len(self.home) * self._nt
        self._ws = model._native.workspace(self.home) if model._native is not None else None
        self._q = [list(q) for q in self.home]
        # 3T2R: the last closed orientation, the warm start of the rotation about the tool axis (with the
        # C evaluator in its warm start, after the legs' joints: pkm_torsion.c)
        self.home_rotation = getattr(model, "closed_home_rotation", None)
        self._closed_rotation = self.home_rotation
        self.out = self._ws.out_array if self._ws is not None else np.zeros(model.out_size)

    @property
    def q(self):
        if self._ws is None:
            return [list(v) for v in self._q]
        flat, nt = self._ws.q[:self._n_q], self._nt
        return [flat[i * nt:(i + 1) * nt] for i in range(len(flat) // nt)]

    @q.setter
    def q(self, q_legs):
        if self._ws is None:
            self._q = [list(v) for v in q_legs]
        else:
            self._ws.q[:self._n_q] = [float(v) for q in q_legs for v in q]

    @property
    def closed_rotation(self):
        """3T2R: the last closed orientation (3 x 3), the warm start of the rotation about the tool axis; else None."""
        if self._ws is None or self.home_rotation is None:
            return self._closed_rotation
        return np.array(self._ws.q[self._n_q:]).reshape(3, 3)

    @closed_rotation.setter
    def closed_rotation(self, rotation):
        if self._ws is None or self.home_rotation is None:
            self._closed_rotation = rotation
        else:
            self._ws.q[self._n_q:] = [float(v) for v in np.asarray(rotation, float).ravel()]

    def reset(self):
        self.q = self.home
        self.closed_rotation = self.home_rotation


_PER_THREAD = threading.local()


def default_data(model):
    """The calling thread's default :class:`Data` of ``model`` (created on first use).

    Used by every call that is given ``data=None``. Per thread, so concurrent default calls never
    race; weakly keyed by the model, so it never keeps a model alive.
    """
    try:
        table = _PER_THREAD.table
    except AttributeError:
        table = _PER_THREAD.table = weakref.WeakKeyDictionary()
    data = table.get(model)
    if data is None:
        data = table[model] = Data(model)
    return data
