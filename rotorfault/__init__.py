"""rotorfault: diagnose coexisting faults of rotating machines from shaft vibration.

Stages (each imports only from the ones before it)::

    simulate  ->  features  ->  models  ->  pipelines
"""

__version__ = "0.1.0"
