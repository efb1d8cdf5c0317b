"""Robot definitions: read and validate the YAML contract, split structure from values."""
