# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json cut in half (interrupted copy)
robot: 3RRR
tamper:
- op: truncate
  file: model.json
  keep_fraction: 0.5
expect:
  error: ArtifactError
  match: not valid JSON
