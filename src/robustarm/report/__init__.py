"""Figures, HTML report and results files."""
