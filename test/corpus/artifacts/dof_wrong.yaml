# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: dof of another robot (re-sealed)
robot: 3RRR
tamper:
- op: set
  key: dof
  value: 4
expect:
  error: ArtifactError
  match: platform_dof does not have dof
