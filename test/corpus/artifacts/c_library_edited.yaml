# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the compiled C library edited after generation
robot: 3RRR
tamper:
- op: append
  file: model_functions.so
  text: "\0"
expect:
  error: ArtifactError
  match: does not match its checksum
