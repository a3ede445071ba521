"""robustarm.studies."""
