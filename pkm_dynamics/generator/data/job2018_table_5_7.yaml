# Job 2018, Studienarbeit, Leibniz Universität Hannover, Table 5.7: weighted operation counts
# (± 1, × 1, / 4, sin/cos 10, assignment 1) of the optimised generated code of the three methods,
# in the form τ = M z̈ + c + g with all joint coordinates given. OpenSYMORO with DynPar 2,
# Abdellatif and ParaDyn with DynPar 3 (base parameters). `jacobian` only where the thesis gives it.
# Read by pkm_dynamics/generator/job2018.py (the report and bench/bench_core.py).
methods:
  opensymoro: {label: OpenSYMORO, parameters: 2}
  abdellatif: {label: Abdellatif, parameters: 3}
  paradyn: {label: ParaDyn, parameters: 3}
robots:
  3RPR:
    tau: {opensymoro: 1009, abdellatif: 711, paradyn: 684}
  3RRR:
    tau: {opensymoro: 1288, abdellatif: 1103, paradyn: 955}
  delta:
    tau: {opensymoro: 4634, abdellatif: 2072, paradyn: 1905}
  4PRRR:
    tau: {opensymoro: 2418, abdellatif: 1385, paradyn: 1132}
  6UPS:
    tau: {opensymoro: 5059, abdellatif: 5229, paradyn: 4476}
    jacobian: {opensymoro: 6770, abdellatif: 1060, paradyn: 1097}
