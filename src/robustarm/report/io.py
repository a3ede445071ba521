"""Results files for the report and the CLI: :mod:`robustarm.outputs` (provenance, JSON, CSV, atomic output)."""

from ..outputs import OutputDir, atomic_output, csv_text, dumps, provenance, to_jsonable

__all__ = ["OutputDir", "atomic_output", "csv_text", "dumps", "provenance", "to_jsonable"]
