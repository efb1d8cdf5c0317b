# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: operation_counts is a list
robot: 3RRR
tamper:
- op: set
  key: operation_counts
  value:
  - 1
  - 2
expect:
  error: ArtifactError
  match: operation_counts
