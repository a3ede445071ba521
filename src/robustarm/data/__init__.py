"""Data files shipped with robustarm (the seed scenario)."""
