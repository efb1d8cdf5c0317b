# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: a 20000-character description
robot: 3RRR
tamper:
- op: set
  key: description
  value_repeat:
  - x
  - 20000
expect:
  error: ArtifactError
  match: description
