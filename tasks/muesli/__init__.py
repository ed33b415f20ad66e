"""The muesli dataset (paper, Section V-B, Table V): 60 bimanual demonstrations of four subtasks.

``python -m tasks.muesli.generate`` rewrites ``spec.json``, ``ground_truth.json`` and
``demonstrations/`` here from the spec, reproducibly (seeded).
"""
