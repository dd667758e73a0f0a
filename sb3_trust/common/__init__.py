"""Building blocks shared by sb3-trust's algorithms."""
