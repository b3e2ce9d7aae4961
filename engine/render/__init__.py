"""Rendering helpers that are independent of any backend (image metrics for validation)."""
