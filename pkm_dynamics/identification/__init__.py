"""Identification of a PKM's dynamics parameters from its logs (a front end, like ros/ or sweep/).

- :mod:`.regression`: the stacked actuator-space base regressor τ_a = J_s^qa⁻ᵀ Y_b p_b (+ friction
  and offset columns), weighted least squares with σ per parameter, essential parameters;
- :mod:`.signals`: zero-phase filtering and differentiation of the encoder log;
- :mod:`.logs`: actuator positions and efforts (JointState) of a bag, with its checks;
- :mod:`.excitation`: the optimised periodic Fourier-series excitation trajectory and its bag;
- :mod:`.consistent`: the physically consistent solution (a semidefinite program, CVXPY);
- :mod:`.pipeline`: bag -> forward kinematics -> filtering -> regressor -> estimate -> report.

Method: Gautier & Khalil (1990, base parameters; 1992, exciting trajectories), Swevers et al.
(1997, periodic Fourier-series excitation), Pham & Gautier (1991, essential parameters), Wensing
et al. (2017, physical consistency as linear matrix inequalities on the pseudo-inertia).
"""
