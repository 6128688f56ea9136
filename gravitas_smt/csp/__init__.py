"""csp stage."""
