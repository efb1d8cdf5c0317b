# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json is binary garbage
robot: 3RRR
tamper:
- op: replace
  file: model.json
  hex: fffe00ff7b7d
expect:
  error: ArtifactError
  match: not valid JSON
