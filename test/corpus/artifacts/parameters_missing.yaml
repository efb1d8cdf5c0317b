# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the parameter layout removed
robot: 3RRR
tamper:
- op: delete
  key: parameters
expect:
  error: ArtifactError
  match: lacks the field(s) parameters
