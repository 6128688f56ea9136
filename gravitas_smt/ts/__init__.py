"""ts stage."""
