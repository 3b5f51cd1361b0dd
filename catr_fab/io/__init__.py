"""File I/O: the only modules that read or write files (STYLE: I/O at the edge)."""
