"""Sensor inputs: AIS (MAVLink AIS_VESSEL, NMEA AIVDM) and radar (plots, ARPA TTM)."""
