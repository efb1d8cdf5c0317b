# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: model.json is a symlink to a file outside the folder
robot: 3RRR
tamper:
- op: symlink_outside
  file: model.json
expect:
  error: ArtifactError
  match: cannot read model.json
