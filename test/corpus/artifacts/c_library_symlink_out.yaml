# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the compiled C library is a symlink to a file outside the folder
robot: 3RRR
tamper:
- op: symlink_outside
  file: model_functions.so
expect:
  error: ArtifactError
  match: cannot read model_functions.so
