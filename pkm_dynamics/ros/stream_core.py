"""The node's stream core without ROS: one active Model, the stream's Data, the input checks, the
stamp matcher of the pose/twist/accel triple and the counters.

``InverseDynamicsStream.process(frame_id, values)`` takes one sample (the 19 floats of
``convert.flat_state``) and returns a ``Sample`` to publish or a ``Rejected`` with the reason
(one of ``stats.REASONS``) and a one-line detail; it never raises on a sample. The ROS node only
converts messages, publishes what comes back and logs the reasons.

Models: the core holds exactly one Model per active model (the base model of the definition with
the values file, if any, and the payload applied); a payload change, another values file or a
regenerated base model replaces it in one attribute assignment, so it applies between two
samples. A values file that cannot be applied is refused (ValuesFileError, ArtifactError) before
anything changes. The stream keeps its own Data (warm start) and result buffer for that Model and
renews both when the Model changes; every other caller (the evaluate service, trajectories) uses
``model`` with a Data of its own (``Model.create_data``), so no Data is ever shared between
threads. The stream itself is served by up to two threads (platform/state and the triple): one
lock serialises their use of the stream Data.
"""
from collections import namedtuple
import threading
import time

import numpy as np

from pkm_dynamics.artifact.values_file import read_values_file
from pkm_dynamics.core.errors import ValuesFileError
from pkm_dynamics.ros.convert import all_finite, classify, finite_lists, SampleError, state_vectors_of
from pkm_dynamics.ros.matcher import StampMatcher
from pkm_dynamics.ros.stats import Stats
from pkm_dynamics.runtime.inverse_dynamics import actuation_override

Sample = namedtuple('Sample', 'model names effort position velocity legs_q legs_qd leg_shape torsion',
                    defaults=(None,))
# 3T2R (robot-definition.md "3T2R platforms"): the rotation about the tool axis the legs fix, ψ rad in
# R = R_in Rz(ψ), the platform's orientation R (x, y, z, w) and its full ω (rad/s, frame 0)
Torsion = namedtuple('Torsion', 'angle orientation angular_velocity')
Rejected = namedtuple('Rejected', 'reason detail count', defaults=(1,))
NO_PAYLOAD = (0.0, (0.0, 0.0, 0.0), (0.0,) * 6)


def check_joint_names(names, model):
    """Raise ValueError if a joint_names override does not fit ``model``'s actuators."""
    if names and len(names) != model.n_actuators:
        raise ValueError(f'joint_names: {len(names)} names for {model.n_actuators} actuators of '
                         f'{model.name}')


def actuation_of(preload, model):
    """The ``actuation`` argument of Model.inverse_dynamics_into for an ``actuator_preload``
    parameter: None for [] (the model's own efforts); ValueError with the reason when the
    preload does not fit ``model`` (its length, or a robot without actuation redundancy, whose
    efforts have no null space to preload)."""
    if not preload:
        return None
    if not model.redundant:
        raise ValueError(f'actuator_preload: {model.name} is not redundantly actuated ({model.n_actuators} '
                         f'actuators for {model.dof} DOF), so its efforts have no null space to preload')
    if len(preload) != model.n_actuators:
        raise ValueError(f'actuator_preload: {len(preload)} numbers for {model.n_actuators} actuators of '
                         f'{model.name}')
    return actuation_override(model, None, preload)


class InverseDynamicsStream:
    """The stream of one node between configure and cleanup (see the module docstring)."""

    def __init__(self, base, base_frame='base', joint_names=(), payload=NO_PAYLOAD,
                 sync_tolerance=0.0, stats=None, matcher_capacity=200, values_file='',
                 load_base=None, actuator_preload=()):
        check_joint_names(joint_names, base)
        self._preload = list(actuator_preload)
        self._actuation = actuation_of(self._preload, base)
        self.stats = stats if stats is not None else Stats()
        self.base_frame = base_frame
        self._joint_names = list(joint_names)
        self._payload = payload
        self._base = base
        # load_base(form): the base model of the definition in DynPar ``form`` (a values file of
        # another form than the base's needs it; None: only files of the base's form)
        self._load_base, self._bases = load_base, {base.info['parameter_form']: base}
        self._values_file = values_file
        self._valued = self._with_values_file(values_file)
        self._model = self._valued.with_payload(*payload)
        self._work = None               # (model, data, out) of the stream thread(s)
        self._names = None              # (model, joint_names, names) of names_for
        self._lock = threading.Lock()
        self.matcher = StampMatcher(int(round(sync_tolerance * 1e9)), capacity=matcher_capacity)

    # ---- the active model ------------------------------------------------------------------
    @property
    def base(self):
        """The base model (definition, no payload) the active model was made from."""
        return self._base

    @property
    def model(self):
        """The active Model (payload applied); callers other than the stream bring their Data."""
        return self._model

    @property
    def values_file(self):
        """The values file the active model uses ('' = the definition's values)."""
        return self._values_file

    def set_payload(self, payload):
        """Apply ``(mass, com, inertia)`` from the next sample on (one new Model)."""
        if payload != self._payload:
            model = self._valued.with_payload(*payload)
            self._payload, self._model = payload, model

    def set_values_file(self, path):
        """Use the values file at ``path`` ('' = the definition's values) from the next sample on,
        the payload kept; a file that cannot be applied raises and changes nothing."""
        if path != self._values_file:
            valued = self._with_values_file(path)
            model = valued.with_payload(*self._payload)
            self._values_file, self._valued, self._model = path, valued, model

    def _with_values_file(self, path, base=None, bases=None):
        """``base`` (default: the base model) with the values file at ``path`` ('' = as it is);
        a file of another parameter form uses the base model of that form (``bases`` keeps them)."""
        base = self._base if base is None else base
        bases = self._bases if bases is None else bases
        if not path:
            return base
        form = read_values_file(path, base.definition).parameter_form
        if form not in bases:
            if self._load_base is None:
                raise ValuesFileError([f'parameter_form: a DynPar {form} values file needs a model '
                                       f'generated with --parameters {form}'], path)
            bases[form] = self._load_base(form)
        return bases[form].with_values_file(path)

    def install(self, base):
        """Switch to a new base model (regeneration), values file and payload kept; joint_names
        must fit, and the values file must fit the new model (else nothing changes); an
        actuator_preload that does not fit the new model is dropped (the efforts are the model's)."""
        check_joint_names(self._joint_names, base)
        bases = {base.info['parameter_form']: base}
        valued = self._with_values_file(self._values_file, base, bases)
        model = valued.with_payload(*self._payload)
        try:
            actuation = actuation_of(self._preload, base)
        except ValueError:
            self._preload, actuation = [], None
        self._base, self._bases, self._valued, self._model, self._actuation = base, bases, valued, model, actuation

    def set_preload(self, preload):
        """The ``actuator_preload`` from the next sample on; ValueError (the reason) if it does not fit."""
        actuation = actuation_of(list(preload), self._base)
        self._preload, self._actuation = list(preload), actuation

    def set_settings(self, base_frame, joint_names, sync_tolerance):
        """The run-time parameters the core checks against (validated by the caller)."""
        check_joint_names(joint_names, self._base)
        self.base_frame = base_frame
        self._joint_names = list(joint_names)
        self.matcher.tolerance_ns = int(round(sync_tolerance * 1e9))

    def names_for(self, model):
        """Actuator names of ``model``: the joint_names override where it fits, else the
        definition's. The same list object while neither changes (the node then reuses its
        output message)."""
        cached = self._names
        if cached is not None and cached[0] is model and cached[1] is self._joint_names:
            return cached[2]
        names = self._joint_names
        names = list(names) if names and len(names) == model.n_actuators else list(model.actuator_names)
        self._names = (model, self._joint_names, names)
        return names

    # ---- checks ----------------------------------------------------------------------------
    def check_frame(self, frame_id):
        if frame_id != self.base_frame:
            raise SampleError('frame_id', f'frame_id {frame_id[:64]!r} != base_frame '
                              f'{self.base_frame!r}')

    def _reject(self, reason, detail, n=1):
        self.stats.reject(reason, n)
        return Rejected(reason, detail, n)

    # ---- the stream ------------------------------------------------------------------------
    def add_part(self, kind, stamp_ns, msg):
        """One pose/twist/accel message into the matcher: ``(matched, rejections)``, matched a
        dict kind -> msg when the triple is complete (else None), rejections a list of
        ``Rejected`` (time jumps, messages dropped unmatched)."""
        m = self.matcher
        rejections = []
        with self._lock:
            before, jumps = m.dropped_total, m.time_jumps
            out = m.add(kind, stamp_ns, msg)
            jumped, lost = m.time_jumps - jumps, m.dropped_total - before
        if jumped:
            rejections.append(self._reject(
                'time_jump', f'{kind} stamp {stamp_ns // 1_000_000_000} s jumped; the matcher '
                'restarted from the new time', jumped))
        if lost:
            rejections.append(self._reject(
                'unmatched', f'{lost} pose/twist/accel message(s) without partners within '
                'sync_tolerance', lost))
        matched = None if out is None else {k: v[1] for k, v in out.items()}
        return matched, rejections

    def process(self, frame_id, values, other_frame_ids=()):
        """One sample; ``values``: the 19 floats of convert.flat_state. A Sample or a Rejected."""
        t0 = time.perf_counter()
        self.stats.inc('samples_in')
        with self._lock:
            model = self._model
            work = self._work
            if work is None or work[0] is not model:
                if work is not None:
                    self.stats.inc('model_swaps')
                # the stream's own Data (warm start) and buffer: the lean call allocates nothing
                work = self._work = (model, model.create_data(), np.empty(model.out_size))
            _, data, out = work
            try:
                self.check_frame(frame_id)
                for other in other_frame_ids:
                    self.check_frame(other)
                if self._actuation is None:       # the model's own efforts (the call of every robot)
                    model.inverse_dynamics_into(data, out, *state_vectors_of(values))
                else:                             # a redundant robot's actuator_preload
                    model.inverse_dynamics_into(data, out, *state_vectors_of(values),
                                                actuation=self._actuation)
                lay = model.out_layout
                effort = out[lay['actuator_efforts']].tolist()
                position = out[lay['actuator_positions']].tolist()
                velocity = out[lay['actuator_velocities']].tolist()
                legs_q = out[lay['leg_joint_positions']].tolist()
                legs_qd = out[lay['leg_joint_velocities']].tolist()
                if not finite_lists(effort, position, velocity, legs_q, legs_qd):
                    raise SampleError('non_finite_output', 'result contains NaN/inf')
                torsion = (Torsion(float(out[lay['torsion']][0]), out[lay['orientation']].tolist(),
                                   out[lay['angular_velocity']].tolist()) if 'torsion' in lay else None)
            except Exception as exc:  # noqa: BLE001 - a sample never ends the stream
                return self._reject(classify(exc), str(exc))
        leg_shape = (len(model.definition.legs), model.definition.n_leg_joints)
        self.stats.inc('samples_out')
        self.stats.latency(time.perf_counter() - t0)
        return Sample(model, self.names_for(model), effort, position, velocity, legs_q, legs_qd,
                      leg_shape, torsion)

    def evaluate(self, frame_id, values):
        """``(model, InverseDynamicsResult)`` of one state with a Data of its own (the evaluate
        service); raises SampleError or the library's errors (see convert.classify)."""
        model = self._model
        self.check_frame(frame_id)
        preload = self._actuation[1] if self._actuation is not None else None
        r = model.inverse_dynamics(*state_vectors_of(values), data=model.create_data(), preload=preload)
        if not all_finite(r.actuator_efforts, r.actuator_positions, r.actuator_velocities,
                          r.platform_wrench, r.leg_joint_positions, r.leg_joint_velocities):
            raise SampleError('non_finite_output', 'result contains NaN/inf')
        return model, r
