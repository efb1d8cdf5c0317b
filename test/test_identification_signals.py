"""Filtering of identification logs against a plant integrated exactly: a mass m driven by efforts
held over each sample period (zero-order hold, as a controller's commands are), its positions
sampled at 1 kHz. The filtered m·q̈ must equal the filtered efforts at the states' instants."""

import numpy as np
import pytest

from pkm_dynamics.identification.regression import IdentificationError
from pkm_dynamics.identification.signals import filtered_motion

RATE, CUTOFF, MASS = 1000.0, 20.0, 2.5


def held_effort_log(seconds=6.0):
    """(positions (N, 1), efforts (N, 1)): effort k acts from sample k to k + 1; exact integration."""
    dt = 1.0 / RATE
    t = np.arange(int(seconds * RATE) + 1) * dt
    effort = 3.0 * np.sin(2 * np.pi * 0.4 * t) + 1.5 * np.cos(2 * np.pi * 0.9 * t) + 0.8 * np.sin(2 * np.pi * 1.3 * t)
    x, v = np.zeros(len(t)), 0.0
    for k in range(len(t) - 1):
        a = effort[k] / MASS
        x[k + 1] = x[k] + v * dt + 0.5 * a * dt ** 2
        v += a * dt
    return x[:, None], effort[:, None]


def relative_error(positions, efforts, delay):
    q, qd, qdd, tau = filtered_motion(positions, efforts, RATE, CUTOFF, delay)
    keep = slice(len(q) // 4, 3 * len(q) // 4)    # the mass drifts (it starts at rest): the filters' edges are far off
    return float(np.sqrt(np.mean((MASS * qdd[keep] - tau[keep]) ** 2)) / np.sqrt(np.mean(tau[keep] ** 2)))


def test_held_efforts_are_aligned_with_the_states():
    positions, efforts = held_effort_log()
    unaligned, early, aligned, late = (relative_error(positions, efforts, d) for d in (0.0, 0.25, 0.5, 0.75))
    assert unaligned > 1e-3                 # the half-sample lag: about 2π f T/2 of the efforts' content
    assert aligned < 0.2 * unaligned and aligned < 4e-4, (aligned, unaligned)
    assert aligned < 0.5 * min(early, late)     # the lag of a held effort is half a sample, not more or less


@pytest.mark.parametrize("delay", [-0.1, 1.5, float("nan")])
def test_effort_delay_outside_one_sample_is_refused(delay):
    positions, efforts = held_effort_log(1.0)
    with pytest.raises(IdentificationError, match="effort-delay"):
        filtered_motion(positions, efforts, RATE, CUTOFF, delay)
