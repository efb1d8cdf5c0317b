# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: artifact_format given as a string
robot: 3RRR
tamper:
- op: set
  key: artifact_format
  value: '4'
expect:
  error: ArtifactError
  match: format unknown
