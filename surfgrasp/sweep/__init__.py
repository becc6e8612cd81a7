"""Sweeps: Hydra multiruns of the DVC pipeline with a shared, content-addressed cache."""
