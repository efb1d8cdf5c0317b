# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model_functions.py edited after generation
robot: 3RRR
tamper:
- op: append
  file: model_functions.py
  text: '

    import os

    '
expect:
  error: ArtifactError
  match: does not match its checksum
