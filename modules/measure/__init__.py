"""Measuring modules: quantities computed inside a running graph for recording (errors)."""
