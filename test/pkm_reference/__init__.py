"""Independent numeric references for validating generated models (tests, bag generation).

Nothing in the library imports this package; it depends on Pinocchio (``pin``), which is a test
dependency only.
"""
