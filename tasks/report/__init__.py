"""Debugging views of a mission run: the selector's timeline and the report page."""
