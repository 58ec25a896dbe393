"""Thin pythonfmu wrappers, one per component, and their build (issue 3: component contract and FMUs)."""
