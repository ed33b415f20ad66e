"""Errors for bad input: each message names the file and the item at fault."""


class InputError(ValueError):
    """Bad user input (a demonstration, a model file, a parameter); the command exits with code 2."""


class SpecError(InputError):
    """An invalid task specification; the message names the file, the subtask and the item at fault."""


class ModelError(InputError):
    """An invalid model file or model operation; the message names the file and the item."""
