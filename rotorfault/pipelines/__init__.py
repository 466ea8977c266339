"""Pipelines stage: the command line and end-to-end jobs."""
