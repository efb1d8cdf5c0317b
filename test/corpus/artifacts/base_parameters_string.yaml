# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: base_parameters is a string
robot: 3RRR
tamper:
- op: set
  key: base_parameters
  value: all
expect:
  error: ArtifactError
  match: base_parameters
