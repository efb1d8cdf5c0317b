# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: module_sha256 replaced (re-sealed)
robot: 3RRR
tamper:
- op: set
  key: module_sha256
  value: '0000000000000000000000000000000000000000000000000000000000000000'
expect:
  error: ArtifactError
  match: does not match its checksum
