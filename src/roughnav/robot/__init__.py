"""Robots: what trajectory planning needs of a chassis, and the three-axle articulated rover."""
