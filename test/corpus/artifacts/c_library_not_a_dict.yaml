# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: c_library is a string
robot: 3RRR
tamper:
- op: set
  key: c_library
  value: model_functions.so
expect:
  error: ArtifactError
  match: c_library
