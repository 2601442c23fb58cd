"""Planners: from a wanted displacement to device commands (single taps, reachable cones)."""
