# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: DynPar 3 claimed without base parameters
robot: 3RRR
tamper:
- op: set
  key: parameter_form
  value: 3
expect:
  error: ArtifactError
  match: without base_parameters
