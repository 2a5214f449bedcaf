"""Autopilot companion for autonomous surface vessels (Eriksen 2019)."""

__version__ = "0.1.0"
