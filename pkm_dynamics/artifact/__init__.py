"""The precompiled model on disk: its format, the C evaluator every artifact library contains,
compilation, and loading from verified bytes only.

The artifact is the data between generation and runtime: both import this stage, neither imports
the other (the import contract in ``.importlinter``)."""
