"""The data language: expressions, statements, declarations, the reference interpreter."""
