"""HTML design report (issue 7)."""
