"""Bundled software-in-the-loop boat simulator that speaks MAVLink like ArduPilot Rover."""
