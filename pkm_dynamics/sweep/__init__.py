"""Dimensional synthesis: many dimensionings of one structure on a task trajectory."""
