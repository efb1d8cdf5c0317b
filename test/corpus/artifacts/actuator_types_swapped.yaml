# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: actuator types that contradict the definition (re-sealed)
robot: 3RRR
tamper:
- op: set
  key: actuator_types
  value:
  - P
  - P
  - P
expect:
  error: ArtifactError
  match: do not match the definition
