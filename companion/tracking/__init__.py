"""Tracking of other vessels: NCV Kalman filter, PDAF bank with M-of-N track
management, least-squares retrodiction (Paper D) and AIS/radar fusion.

The entry point is :class:`companion.tracking.tracker.Tracker`.
"""
