"""Sim-to-real gap diagnosis: experiment format, twist estimation, effect fitting, reports, synthetic data."""
