"""Pictures of a robot definition (``pkm-dynamics show``)."""
