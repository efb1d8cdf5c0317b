"""Symbolic model generation (SymPy). Imported only when a model is generated, never at run time."""
