"""py_trees execution layer for temporal task models."""
