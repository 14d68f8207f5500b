"""The command lines: ``skygrip-evaluate`` (:mod:`~skygrip_agents.cli.evaluate`) and ``skygrip-train``
(:mod:`~skygrip_agents.cli.train`); ``evaluate.py`` and ``train.py`` at the repository's root run them.

The top layer: nothing in the package imports it. Scripts and benchmarks use the shared helpers
of :mod:`skygrip_agents.common` (``ArgumentParser``, ``exit_on_error``, ...) instead.
"""
