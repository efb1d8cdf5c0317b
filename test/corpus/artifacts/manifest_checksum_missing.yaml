# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: manifest_sha256 removed
robot: 3RRR
tamper:
- op: delete
  key: manifest_sha256
  reseal: false
expect:
  error: ArtifactError
  match: lacks the field(s) manifest_sha256
