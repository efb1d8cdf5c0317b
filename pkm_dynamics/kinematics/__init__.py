"""Numeric kinematics from a definition's values: MDH chain frames, leg inverse kinematics with the
assembly-mode check, and the built-in platform motions."""
