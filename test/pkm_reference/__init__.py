"""Independent numeric references for validating generated models (tests, benches, the logs in bags/).

Test tooling only: it is not installed and nothing in ``pkm_dynamics`` imports it. It depends on
Pinocchio (``pin``) and shares no code with the generator or the runtime except the definition
reader (it is built from a definition's numbers, ``RobotDefinition.values()``).
"""
