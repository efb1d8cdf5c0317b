# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: regressor columns swapped, re-sealed
robot: 3RRR
tamper:
- op: swap
  key: regressor_parameters
  i: 0
  j: 1
expect:
  error: ArtifactError
  match: do not match the definition
