# Artifact corpus case: applied to a fresh copy of the 3RRR artifact;
# ops and fields are described in test/test_artifact_corpus.py.
description: a consistent artifact whose code raises on load
robot: 3RRR
tamper:
- op: write_module
  text: 'raise SystemExit(0)

    '
expect:
  error: ArtifactError
  match: does not load
