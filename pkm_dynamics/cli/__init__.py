"""The ``pkm-dynamics`` command line (one module per command group, :mod:`.main` dispatches)."""
