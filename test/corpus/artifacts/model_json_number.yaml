# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json is a number
robot: 3RRR
tamper:
- op: replace
  file: model.json
  text: '4'
expect:
  error: ArtifactError
  match: expected an object
