# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model_functions.py is a directory
robot: 3RRR
tamper:
- op: make_dir
  file: model_functions.py
expect:
  error: ArtifactError
  match: model_functions.py
