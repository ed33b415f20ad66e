"""The electric-motor disassembly dataset (paper, Section V-A): 216 synthetic demonstrations.

``python -m tasks.motor_disassembly.generate`` rewrites ``spec.json``, ``ground_truth.json`` and
``demonstrations/`` here from the spec, reproducibly (seeded).
"""
