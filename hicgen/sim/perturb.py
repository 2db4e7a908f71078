"""STAND-IN (engineer T, until engineer P's branch is merged): the perturbation hooks of the plant
contract; P's version adds QNoise, QGlitch, ExtraLatency, FTDropout, FTBiasDrift, FTNoiseScale,
PayloadError."""

from __future__ import annotations


class Perturbation:
    """Hooks a plant calls; each defaults to the identity (plant contract)."""

    def on_reset(self, plant) -> None:
        """Called once after the plant is reset (true-plant changes go here)."""

    def on_measure(self, plant, m):
        """Measurement -> Measurement, each control tick."""
        return m

    def on_apply(self, plant, tau):
        """Commanded torque -> applied torque, each control tick."""
        return tau
