"""The application: scenarios, datasets and the ``ttm`` command."""
