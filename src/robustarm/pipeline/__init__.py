"""robustarm.pipeline."""
