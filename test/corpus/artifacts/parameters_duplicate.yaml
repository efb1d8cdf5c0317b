# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: a parameter name repeated
robot: 3RRR
tamper:
- op: set
  key: parameters
  value:
  - m1
  - m1
expect:
  error: ArtifactError
  match: parameters
