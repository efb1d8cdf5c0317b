"""The node's DiagnosticStatus: level and message from what went wrong since the last report
(watchdog first, then stream callback failures, the lifecycle state, rejected samples, a failed
regeneration), and the key/values of stats.diagnostic_values."""
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from pkm_dynamics.ros.convert import bounded
from pkm_dynamics.ros.stats import diagnostic_values


class NodeDiagnostics:
    def __init__(self, name, stats):
        self._name, self._stats = name, stats
        self._reported_errors = 0

    def restart(self):
        """A new stream (configure): its callback failures count from zero."""
        self._reported_errors = 0

    def _level(self, state, runner, watchdog_problem):
        errors = runner.errors if runner is not None else 0
        new_errors, self._reported_errors = errors - self._reported_errors, errors
        if watchdog_problem:
            return DiagnosticStatus.ERROR, bounded(watchdog_problem, 200)
        if new_errors > 0:
            return DiagnosticStatus.ERROR, bounded(f'{new_errors} stream callback failure(s): '
                                                   f'{runner.last_error}', 200)
        if state != 'active':
            return DiagnosticStatus.WARN, f'lifecycle state {state}: not publishing'
        new_rejects = self._stats.rejected_since_last_report()
        if new_rejects:
            return DiagnosticStatus.WARN, f'{new_rejects} sample(s) rejected in the last period'
        if 'last failed' in self._stats.regeneration:
            return DiagnosticStatus.WARN, 'last regeneration failed'
        return DiagnosticStatus.OK, 'ok'

    def array(self, stamp, state, runner, model, watchdog_problem, extra):
        """The DiagnosticArray to publish; ``model`` None while unconfigured."""
        st = DiagnosticStatus(name=f'{self._name}: inverse dynamics')
        st.level, st.message = self._level(state, runner, watchdog_problem)
        extra = {'lifecycle_state': state, **extra,
                 'stream_errors': runner.errors if runner else 0,
                 'last_stream_error': runner.last_error if runner else '',
                 'watchdog': watchdog_problem or 'ok'}
        if model is not None:
            st.hardware_id = model.name
            pairs = diagnostic_values(self._stats, model, extra)
        else:
            pairs = list(extra.items())
        st.values = [KeyValue(key=k, value=bounded(v, 400)) for k, v in pairs]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = stamp
        return arr
