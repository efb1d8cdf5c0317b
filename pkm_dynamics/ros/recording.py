"""The node's ``record_path`` wiring: opens the recorder (recorder.py) on configure, records a
message without ever disturbing the stream (a failure or a full queue is counted in
``record_errors`` and logged, throttled), flushes once a second and closes on cleanup."""
from pkm_dynamics.ros.recorder import Recorder


class NodeRecording:
    """The recording of one configured node; ``record`` is safe from any thread."""

    def __init__(self, path, base, node, base_frame, stats, warn):
        # an existing or unwritable file refuses configure (BagError from the constructor)
        self._recorder = Recorder(path, Recorder.robot_info(
            base, node_name=node.get_name(), base_frame=base_frame),
            clock=lambda: node.get_clock().now().nanoseconds, overwrite=False)
        self._logger = node.get_logger()
        self._stats = stats
        self._warn = warn

    def record(self, topic, msg, type_name=None):
        """Log a message; ``msg``: a message, or its CDR bytes with ``type_name``."""
        rec = self._recorder
        try:
            if not rec.write(topic, msg, type_name=type_name) and not rec.closed:
                self._stats.inc('record_errors')     # the recorder's queue is full: not recorded
        except Exception as exc:  # noqa: BLE001 - the sample is still processed, only not logged
            self._stats.inc('record_errors')
            if self._warn('record_error') is not None:
                self._logger.warn(f'record_path: message on {topic} not recorded: {exc}')

    def status(self):
        """The recorder's counts for /diagnostics (written, pending, pending bytes, dropped)."""
        return self._recorder.status()

    def flush(self):
        """Bounds what a crash can lose to about a second (called by the 1 Hz timer)."""
        try:
            self._recorder.flush()
        except Exception as exc:  # noqa: BLE001
            self._logger.error(f'record_path: {exc}')

    def close(self):
        try:
            self._recorder.close()
        except Exception as exc:  # noqa: BLE001
            self._logger.error(f'record_path: {exc}')
