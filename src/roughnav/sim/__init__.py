"""Execution simulation: drive a plan with odometry drift and landmark fixes, many times."""
