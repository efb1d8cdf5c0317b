"""ROS 2 shell around the pkm_dynamics library (node, stamp matcher, parameters, diagnostics).

The dynamics are computed by :mod:`pkm_dynamics` only; this package converts messages, checks
frames and parameters, counts rejected samples and publishes.
"""
