"""Sensing (docs/model.md §2): sector distances, target bearing, the states they make."""
