"""HTML design report (docs/files.md "Report and manifest")."""
