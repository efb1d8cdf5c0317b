"""Foundation shared by every stage: errors, rotations, the package version, numeric checks."""
