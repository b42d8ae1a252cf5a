"""Declares the ramp kind (ramp.py) in every Python process started with this folder on its PYTHONPATH:
the API and the worker of tests/e2e/test_dashboard_kinds.py."""
import ramp

ramp.declare()
