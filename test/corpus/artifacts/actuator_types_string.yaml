# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: actuator_types is a string, not a list
robot: 3RRR
tamper:
- op: set
  key: actuator_types
  value: X
expect:
  error: ArtifactError
  match: actuator_types
