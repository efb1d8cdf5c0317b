# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: the C library file is an absolute path
robot: 3RRR
tamper:
- op: set
  key: c_library.file
  value: /tmp/evil.so
expect:
  error: ArtifactError
  match: c_library
