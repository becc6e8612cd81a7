"""Perception of raw sensor data: tabletop scene segmentation."""
