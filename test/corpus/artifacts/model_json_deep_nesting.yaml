# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json nested 100000 levels deep
robot: 3RRR
tamper:
- op: replace
  file: model.json
  text_repeat:
  - '['
  - 100000
expect:
  error: ArtifactError
  match: not valid JSON
