"""Errors, argument checks, atomic file writes and progress bars: the leaf layer (private)."""
