"""Encounter scenarios: a YAML format (docs/scenarios.md), a lock-step in-process
runner (SITL physics + traffic + sensors + tracker + short-term COLAV + controller),
reports and the ``companion scenario`` command."""
