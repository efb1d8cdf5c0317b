# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: structure_sha256 of another structure (re-sealed)
robot: 3RRR
tamper:
- op: set
  key: structure_sha256
  value: '1111111111111111111111111111111111111111111111111111111111111111'
expect:
  error: ArtifactError
  match: stale
