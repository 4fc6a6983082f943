"""Compiled helpers shared by the stages (one heap, one neighbour table, one bilinear, one angle wrap)."""
