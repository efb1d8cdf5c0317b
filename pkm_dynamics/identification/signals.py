"""Zero-phase filtering and differentiation of an encoder log (SciPy).

Positions and efforts pass the same zero-phase Butterworth low-pass (``filtfilt``: no delay, so
the efforts stay aligned with the states; the same filter on both is the "parallel filtering" of
Gautier 1997, which keeps τ = Y p exact on the filtered signals). Velocities and accelerations are
Savitzky–Golay derivatives (a local cubic fit, zero-phase) of the filtered positions. After the
filter the signal has no content above the cut-off, so the rows are decimated to a few samples per
cut-off period (``decimation``, the Nyquist rate of the filtered signal): the regression then sees
the same information in far fewer rows, and rows whose noise is nearly uncorrelated, which the σ
of least squares assumes (denser rows of a low-passed signal share their noise, and σ would come
out too small).

Efforts held over a control period: a controller's commanded effort sample k (stamped t_k, with the
state it was computed from) acts from t_k to t_k+1 (a zero-order hold). The smooth effort the
dynamics see at t_k is the mean of the samples either side of it, (τ_k−1 + τ_k)/2: the log's
efforts lag its states by half a sample, and ``effort_delay`` (in samples, 0.5 for a held command,
0 for an effort measured at t_k) takes that lag out. Left in, it is an error δ·dτ/dt that the
least squares reads as parameters (a bias of several σ on a 1 kHz log of a 6-DOF robot).
"""

import math

import numpy as np
from scipy.signal import butter, filtfilt, savgol_filter

from pkm_dynamics.identification.regression import IdentificationError

FILTER_ORDER = 4
CUTOFF_FRACTION = 0.02       # default cut-off: 2 % of the sample rate (20 Hz at 1 kHz)
HELD_EFFORT_DELAY = 0.5      # samples: commanded efforts are held from their sample to the next
NYQUIST_ROWS = 2             # decimated rows per cut-off period: the Nyquist rate of the filtered signal


def default_cutoff(rate):
    """Hz: the default low-pass cut-off for a log sampled at ``rate`` Hz."""
    return CUTOFF_FRACTION * rate


def sample_rate(stamps_ns, where):
    """Hz from the stamps (ns); uneven or repeated stamps are an IdentificationError."""
    dt = np.diff(np.asarray(stamps_ns, dtype=np.int64)) * 1e-9
    if len(dt) == 0 or np.any(dt <= 0):
        raise IdentificationError(f"{where}: the stamps do not increase (a sorted log at a fixed rate is needed)")
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 0.25 * step:
        raise IdentificationError(f"{where}: the samples are not at a fixed rate (steps {dt.min():.3g} to "
                                  f"{dt.max():.3g} s; resample the log first)")
    return 1.0 / step


def filtered_motion(positions, efforts, rate, cutoff, effort_delay=HELD_EFFORT_DELAY):
    """(q, q̇, q̈, τ) (N, n) each: zero-phase low-passed positions with their derivatives, and the
    efforts at the states' instants (``effort_delay``: how many samples the efforts lag, see above)."""
    if not (math.isfinite(cutoff) and 0 < cutoff < 0.5 * rate):
        raise IdentificationError(f"--cutoff {cutoff:g} Hz must be in (0, {0.5 * rate:g}) (half the sample rate)")
    efforts = aligned_efforts(efforts, effort_delay)
    b, a = butter(FILTER_ORDER, cutoff / (0.5 * rate))
    pad = 3 * max(len(a), len(b))
    if len(positions) <= pad + 1:
        raise IdentificationError(f"the log has {len(positions)} samples, too short to filter "
                                  f"(more than {pad + 1} needed)")
    q = filtfilt(b, a, positions, axis=0)
    tau = filtfilt(b, a, efforts, axis=0)
    window = _window(rate, cutoff, len(q))
    dt = 1.0 / rate
    qd = savgol_filter(q, window, 3, deriv=1, delta=dt, axis=0)
    qdd = savgol_filter(q, window, 3, deriv=2, delta=dt, axis=0)
    return q, qd, qdd, tau


def aligned_efforts(efforts, delay):
    """(N, n) efforts at the instants of the states when the logged ones lag by ``delay`` samples in
    [0, 1]: τ(t_k − delay·T) = (1 − delay) τ_k + delay τ_k−1, linear interpolation, whose amplitude
    error is far below a percent up to the cut-off (the first sample, trimmed later, stays as it is)."""
    if not (isinstance(delay, (int, float)) and math.isfinite(delay) and 0.0 <= delay <= 1.0):
        raise IdentificationError(f"--effort-delay {delay} must be a number of samples in [0, 1]")
    tau = np.array(efforts, dtype=float)
    tau[1:] = (1.0 - delay) * tau[1:] + delay * tau[:-1]
    return tau


def _window(rate, cutoff, n):
    """Odd Savitzky–Golay window of about half a cut-off period (its own low-pass is then above the cut-off)."""
    w = int(0.5 * rate / cutoff) | 1
    return max(5, min(w, (n - 1) | 1 if n % 2 == 0 else n))


def decimation(rate, cutoff, requested=None):
    """Keep every k-th filtered sample: ``requested``, or k = rate / (NYQUIST_ROWS · cut-off)."""
    if requested is not None:
        if not (isinstance(requested, int) and requested >= 1):
            raise IdentificationError(f"--decimate must be an integer >= 1, got {requested}")
        return requested
    return max(1, int(rate / (NYQUIST_ROWS * cutoff)))


def trimmed(n, rate, cutoff):
    """slice that drops the filter's edge transients (a few cut-off periods at each end)."""
    edge = min(int(3 * rate / cutoff), n // 4)
    return slice(edge, n - edge)
