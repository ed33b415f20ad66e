"""Mission sweeps: many clean-up missions over random scenes or scene files, on local processes or on Ray,
with the statistics a robotics team trusts a model and a robot by (``ttm mission sweep``).

``sweep`` plans and runs the missions and holds the ``ttm-sweep/1`` format, ``stats`` the statistics,
``report`` the summary, figure and HTML report, ``ray_executor`` the Ray engine (optional: the ``ray``
extra), ``command`` the command line. The local engine is :class:`ttm.parallel.LocalExecutor`.
"""
