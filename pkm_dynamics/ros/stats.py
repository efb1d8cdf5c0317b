"""Counters of the node and their DiagnosticStatus key/values (pure Python, thread-safe)."""
import threading
import time

# Reasons a stream sample is rejected (nothing is published for it).
REASONS = (
    'frame_id',          # header.frame_id differs from the base_frame parameter
    'non_finite',        # NaN/inf in pose, twist or accel
    'bad_quaternion',    # orientation that cannot be normalised (zero length)
    'invalid_state',     # the library refused the state (DOF violation, ...)
    'ik_failure',        # leg inverse kinematics did not converge
    'singular',          # parallel/serial singularity
    'outside_limits',    # a joint limit of the definition is exceeded
    'unmatched',         # pose/twist/accel message without partners within sync_tolerance
    'bad_trajectory',    # malformed MultiDOFJointTrajectory (joint count, missing fields)
    'non_finite_output',  # the computed result contained NaN/inf (never published)
    'internal_error',    # any other exception (bug); the node keeps running
    'time_jump',         # pose/twist/accel stamps jumped (matcher reset; sim reset, looped bag)
)


class Stats:
    def __init__(self):
        self._lock = threading.Lock()
        self.samples_in = 0
        self.samples_out = 0
        self.record_errors = 0       # messages record_path could not write (samples still processed)
        self.trajectories_in = 0
        self.trajectories_out = 0
        self.evaluations = 0
        self.evaluations_failed = 0
        self.rejected = {r: 0 for r in REASONS}
        self.last_latency = None
        self.worst_latency = 0.0
        self.regeneration = 'idle'
        self.regenerations_ok = 0
        self.regenerations_failed = 0
        self.model_swaps = 0
        self.input_lost = 0          # input lost before the node took it (sequence gaps)
        self.incompatible_qos = 0    # incompatible-QoS events on the node's subscriptions
        self.samples_inactive = 0    # samples received while the lifecycle node was not active
        self.coupling_angle_failures = 0   # poses whose coupling-row angles did not solve (viewer only)
        self._reported_rejected = 0

    def inc(self, field, n=1):
        with self._lock:
            setattr(self, field, getattr(self, field) + n)

    def reject(self, reason, n=1):
        with self._lock:
            self.rejected[reason] = self.rejected.get(reason, 0) + n

    def latency(self, seconds):
        with self._lock:
            self.last_latency = seconds
            if seconds > self.worst_latency:
                self.worst_latency = seconds

    @property
    def rejected_total(self):
        return sum(self.rejected.values())

    def snapshot(self):
        with self._lock:
            d = {k: v for k, v in self.__dict__.items() if not k.startswith('_')}
            d['rejected'] = dict(self.rejected)
        d['rejected_total'] = sum(d['rejected'].values())
        return d

    def rejected_since_last_report(self):
        with self._lock:
            total = sum(self.rejected.values())
            new = total - self._reported_rejected
            self._reported_rejected = total
        return new


def diagnostic_values(stats, model, extra=None):
    """Ordered (key, value-string) pairs of the node's DiagnosticStatus."""
    s = stats.snapshot()
    ms = (lambda v: 'n/a' if v is None else f'{v * 1e3:.3f}')
    pairs = [
        ('model', model.name),
        ('definition', str(model.definition.source)),
        ('structure_sha256', model.structure_sha256),
        ('values_sha256', getattr(model, 'values_sha256', '')),
        ('model_path', str(model.model_path)),
        ('actuators', ','.join(model.actuator_names)),
        ('samples_in', str(s['samples_in'])),
        ('samples_out', str(s['samples_out'])),
        ('rejected_total', str(s['rejected_total'])),
    ]
    pairs += [(f'rejected_{r}', str(s['rejected'].get(r, 0))) for r in REASONS]
    pairs += [
        ('trajectories_in', str(s['trajectories_in'])),
        ('trajectories_out', str(s['trajectories_out'])),
        ('evaluations', str(s['evaluations'])),
        ('evaluations_failed', str(s['evaluations_failed'])),
        ('last_latency_ms', ms(s['last_latency'])),
        ('worst_latency_ms', ms(s['worst_latency'] if s['last_latency'] is not None else None)),
        ('regeneration', s['regeneration']),
        ('regenerations_ok', str(s['regenerations_ok'])),
        ('regenerations_failed', str(s['regenerations_failed'])),
        ('model_swaps', str(s['model_swaps'])),
        ('record_errors', str(s['record_errors'])),
        ('input_lost', str(s['input_lost'])),
        ('incompatible_qos', str(s['incompatible_qos'])),
        ('samples_inactive', str(s['samples_inactive'])),
    ]
    for k, v in (extra or {}).items():
        pairs.append((k, str(v)))
    return pairs


class Throttle:
    """At most one log line per ``period`` seconds per key; counts what it suppressed."""

    def __init__(self, period=1.0):
        self.period = period
        self._last = {}
        self._suppressed = {}
        self._lock = threading.Lock()

    def __call__(self, key):
        """Return None to stay silent, else the number of messages suppressed since the last one."""
        now = time.monotonic()
        with self._lock:
            last = self._last.get(key)
            if last is not None and now - last < self.period:
                self._suppressed[key] = self._suppressed.get(key, 0) + 1
                return None
            self._last[key] = now
            return self._suppressed.pop(key, 0)
