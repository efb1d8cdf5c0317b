# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: one actuator name fewer than legs
robot: 3RRR
tamper:
- op: set
  key: actuator_names
  value:
  - a
  - b
expect:
  error: ArtifactError
  match: one entry per leg
