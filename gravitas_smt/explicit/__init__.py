"""explicit stage."""
