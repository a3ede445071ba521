"""robustarm.references."""
