# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: dof given as true
robot: 3RRR
tamper:
- op: set
  key: dof
  value: true
expect:
  error: ArtifactError
  match: dof
