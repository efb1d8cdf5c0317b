# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: module points to an absolute path outside the folder
robot: 3RRR
tamper:
- op: set
  key: module
  value: /etc/passwd
expect:
  error: ArtifactError
  match: module
