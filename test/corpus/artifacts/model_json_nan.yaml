# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json uses the non-JSON constant NaN
robot: 3RRR
tamper:
- op: replace
  file: model.json
  text: '{"artifact_format": NaN}'
expect:
  error: ArtifactError
  match: not valid JSON
