# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: two parameter names swapped, checksum not updated
robot: 3RRR
tamper:
- op: swap
  key: parameters
  i: 3
  j: 4
  reseal: false
expect:
  error: ArtifactError
  match: manifest checksum
