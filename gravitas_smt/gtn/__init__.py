"""gtn stage."""
