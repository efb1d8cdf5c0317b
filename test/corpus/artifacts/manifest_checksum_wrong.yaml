# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: manifest_sha256 of another manifest
robot: 3RRR
tamper:
- op: set
  key: manifest_sha256
  value: '0000000000000000000000000000000000000000000000000000000000000000'
  reseal: false
expect:
  error: ArtifactError
  match: manifest checksum
