# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: two parameter names swapped and the manifest checksum recomputed
robot: 3RRR
tamper:
- op: swap
  key: parameters
  i: 3
  j: 4
expect:
  error: ArtifactError
  match: do not match the definition
