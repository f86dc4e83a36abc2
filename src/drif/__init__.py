"""drif: Data-Driven Risk Fields (DRiF), reproduced closed-loop in highway-env."""
__version__ = "0.1.0"
