# Artifact corpus case (issue 8 item 7): applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: module points to an absolute path outside the folder (issue 8 item 7)
robot: 3RRR
tamper:
- op: set
  key: module
  value: /etc/passwd
expect:
  error: ArtifactError
  match: module
