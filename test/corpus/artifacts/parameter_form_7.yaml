# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: parameter form 7
robot: 3RRR
tamper:
- op: set
  key: parameter_form
  value: 7
expect:
  error: ArtifactError
  match: parameter_form
