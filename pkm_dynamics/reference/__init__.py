"""Independent numeric references for validating generated models (tests, bag generation).

The tests use it as their oracle. In the library, only ``make-bag`` (:mod:`pkm_dynamics.bags.make`)
imports it, inside the functions that compute a log's expected efforts and its smooth trajectory,
so that Pinocchio (``pin``, a test dependency) is needed only when a log is made; the runtime,
the generator and the node never import it.
"""
