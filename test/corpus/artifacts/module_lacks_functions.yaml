# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: a consistent artifact without the model functions
robot: 3RRR
tamper:
- op: write_module
  text: 'x = 1

    '
expect:
  error: ArtifactError
  match: lacks the functions
