# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the C library file points outside the folder
robot: 3RRR
tamper:
- op: set
  key: c_library.file
  value: ../evil.so
expect:
  error: ArtifactError
  match: c_library
