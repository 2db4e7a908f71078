"""Simulation side of hicgen: the MuJoCo twin of the configured robot and its scene."""
