# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: module in a subfolder (only plain file names)
robot: 3RRR
tamper:
- op: set
  key: module
  value: sub/model_functions.py
expect:
  error: ArtifactError
  match: module
