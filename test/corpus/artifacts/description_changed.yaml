# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: 'only the description edited: still covered by the checksum'
robot: 3RRR
tamper:
- op: set
  key: description
  value: edited
  reseal: false
expect:
  error: ArtifactError
  match: manifest checksum
