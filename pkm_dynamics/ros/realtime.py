"""Real-time tuning of the stream, on the standard Linux interfaces (no rclpy involved).

Two knobs, both off by default and both refused softly (a warning, never a failed node) where the
process lacks the privilege:

- ``set_fifo_priority(priority)``: the calling thread runs under SCHED_FIFO at ``priority``
  (1..99), as ros2_control's controller_manager does with its ``thread_priority``. A FIFO thread
  that wakes up preempts every normal thread at once instead of waiting for the scheduler's next
  slice. Needs CAP_SYS_NICE or an ``rtprio`` limit (``/etc/security/limits.conf``).
- ``CpuLatencyRequest``: a PM QoS request on ``/dev/cpu_dma_latency`` (the kernel's
  ``Documentation/power/pm_qos_interface.rst``), held as long as the file stays open, as
  cyclictest does. With 0 µs the idle CPUs poll instead of halting, so a wake-up (a DDS sample
  arriving) does not first have to bring a halted CPU back. On a virtual machine this is the
  largest single term of the stream's latency tail (README "Threads and performance"). It costs
  power: each idle CPU spins.
"""
import os
import struct

CPU_DMA_LATENCY = '/dev/cpu_dma_latency'


def set_fifo_priority(priority):
    """Put the calling thread under SCHED_FIFO at ``priority`` (0 = leave it alone).
    Returns None on success (or for 0), else a one-line reason."""
    if not priority:
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    except (OSError, AttributeError, ValueError) as exc:
        return (f'SCHED_FIFO priority {priority} refused ({type(exc).__name__}: '
                f'{getattr(exc, "strerror", None) or exc}); the stream runs at normal priority')
    return None


class CpuLatencyRequest:
    """A PM QoS CPU latency request of ``microseconds`` held while open (-1 = none)."""

    def __init__(self, microseconds, path=None):
        self.microseconds = int(microseconds)
        self.path = path or CPU_DMA_LATENCY
        self._fd = None

    @property
    def held(self):
        return self._fd is not None

    def hold(self):
        """Open the request. Returns None on success (or for -1), else a one-line reason."""
        if self.microseconds < 0 or self._fd is not None:
            return None
        try:
            fd = os.open(self.path, os.O_WRONLY)
        except OSError as exc:
            return (f'CPU latency request of {self.microseconds} us refused ({self.path}: '
                    f'{exc.strerror}); idle CPUs keep their default idle states')
        try:
            os.write(fd, struct.pack('=i', self.microseconds))
        except OSError as exc:
            os.close(fd)
            return f'CPU latency request of {self.microseconds} us not written ({exc.strerror})'
        self._fd = fd
        return None

    def release(self):
        """Close the request (the kernel drops it with the file); idempotent."""
        fd, self._fd = self._fd, None
        if fd is not None:
            os.close(fd)


class RealtimeKnobs:
    """The node's two knobs together: the stream threads' SCHED_FIFO ``priority`` (applied by
    stream.StreamRunner, which reports a refusal) and the CPU latency request held while active;
    ``status`` says what took effect, for /diagnostics (a refusal is shown, not hidden)."""

    def __init__(self, priority, cpu_dma_latency_us):
        self.priority = int(priority)
        self._latency = CpuLatencyRequest(cpu_dma_latency_us)
        self.latency_refused = ''

    @property
    def latency_held(self):
        return self._latency.held

    def hold(self):
        """Hold the CPU latency request (on activate); a one-line reason if refused, else None."""
        refused = self._latency.hold()
        if refused:
            self.latency_refused = refused
        return refused

    def release(self):
        self._latency.release()

    def status(self, priority_refused=''):
        """{'stream_scheduling': ..., 'cpu_dma_latency': ...} as /diagnostics shows them."""
        if not self.priority:
            scheduling = 'normal'
        elif priority_refused:
            scheduling = f'normal ({priority_refused})'
        else:
            scheduling = f'SCHED_FIFO {self.priority}'
        latency = self._latency.microseconds
        if latency < 0:
            request = 'none'
        elif self._latency.held:
            request = f'{latency} us held'
        elif self.latency_refused:
            request = f'not held ({self.latency_refused})'
        else:
            request = f'{latency} us while active'
        return {'stream_scheduling': scheduling, 'cpu_dma_latency': request}
