# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the C source named by c_library is a directory
robot: 3RRR
tamper:
- op: make_dir
  file: model_functions.c
expect:
  error: ArtifactError
  match: model_functions.c is not a regular file
