# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: an actuator type that is neither R nor P
robot: 3RRR
tamper:
- op: set
  key: actuator_types
  value:
  - R
  - R
  - Q
expect:
  error: ArtifactError
  match: actuator_types
