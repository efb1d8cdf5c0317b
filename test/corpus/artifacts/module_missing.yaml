# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model_functions.py deleted
robot: 3RRR
tamper:
- op: remove
  file: model_functions.py
expect:
  error: ArtifactError
  match: cannot read model_functions.py
