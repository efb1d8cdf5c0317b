# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: structure_sha256 is not a sha256
robot: 3RRR
tamper:
- op: set
  key: structure_sha256
  value: x
expect:
  error: ArtifactError
  match: structure_sha256
