"""The campaign's perturbations (issue 10, "`make campaign`"): their ranges, one draw per run from a
seed (plain JSON values), and their realization on the twin: true-plant scene fields, the plant's
perturbation hooks (hicgen.sim.perturb), and hooks armed at a phase of the task (a dropout in the
press or the drag) by the runner's phase records. The controller is told none of it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hicgen.sim import perturb
from hicgen.sim.perturb import (ExtraLatency, FTBiasDrift, FTDropout, FTNoiseScale, PayloadError, Perturbation,
                                QGlitch, QNoise)


@dataclasses.dataclass(frozen=True)
class Ranges:
    """The issue's ranges (SI units). Scales are drawn log-uniformly, offsets uniformly."""

    table_height_m: float = 0.01                       # true table top - configured, +-
    stiffness_scale: tuple[float, float] = (0.2, 5.0)  # x contact stiffness
    friction_scale: tuple[float, float] = (0.5, 1.5)   # x object-table friction (+-50 %)
    object_mass_scale: tuple[float, float] = (0.5, 2.0)
    ft_drift_N: float = 1.0                            # F/T force bias drift over the (nominal) run, at most
    ft_noise_scale: float = 5.0                        # F/T noise x (1 .. this)
    ft_dropout_s: float = 0.05                         # F/T dropout duration
    latency_samples: tuple[int, ...] = (1, 2)          # extra measurement latency (control samples)
    payload_fraction: float = 0.10                     # true hand mass vs calibrated, +-
    q_noise_rad: float = 2e-4                          # encoder noise std, at most
    q_glitch_rad: tuple[float, float] = (1e-2, 1e300)  # one glitched q sample, |value| log-uniform


KINDS = ("table_height", "stiffness", "friction", "object_mass", "ft_drift", "ft_noise", "ft_dropout", "latency",
         "payload", "q_noise", "q_glitch")

# Where a phase-timed perturbation may fall: the phase, and the phase whose end starts it (drag_to_edge).
WINDOWS = {"press": "press ramp", "drag": "press"}


@dataclasses.dataclass(frozen=True)
class Timing:
    """What a draw needs about the task: the nominal run's duration (the drift's "over the run") and
    the durations of the phases a dropout may fall in (s)."""

    run_s: float
    windows: dict  # phase name -> duration (s)
    joints: int


def _log_uniform(rng, lo, hi) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw(kind: str, rng: np.random.Generator, timing: Timing, r: Ranges = Ranges()) -> dict:
    """One perturbation of `kind` drawn from its range: a dict of plain values (the summary's record)."""
    if kind == "table_height":
        return dict(kind=kind, offset_m=float(rng.uniform(-r.table_height_m, r.table_height_m)))
    if kind == "stiffness":
        return dict(kind=kind, scale=_log_uniform(rng, *r.stiffness_scale))
    if kind == "friction":
        return dict(kind=kind, scale=float(rng.uniform(*r.friction_scale)))
    if kind == "object_mass":
        return dict(kind=kind, scale=_log_uniform(rng, *r.object_mass_scale))
    if kind == "ft_drift":  # magnitude over the run, a random direction of the force bias (S axes)
        u = rng.normal(size=3)
        return dict(kind=kind, drift_N=float(rng.uniform(0.0, r.ft_drift_N)), direction=(u / np.linalg.norm(u)).tolist(),
                    over_s=timing.run_s)
    if kind == "ft_noise":
        return dict(kind=kind, scale=float(rng.uniform(1.0, r.ft_noise_scale)), seed=int(rng.integers(2**31)))
    if kind == "ft_dropout":
        phase = str(rng.choice(sorted(timing.windows)))
        return dict(kind=kind, mode=str(rng.choice(["zeros", "frozen"])), phase=phase, duration_s=r.ft_dropout_s,
                    offset_s=float(rng.uniform(0.0, max(0.0, timing.windows[phase] - r.ft_dropout_s))))
    if kind == "latency":
        return dict(kind=kind, samples=int(rng.choice(r.latency_samples)))
    if kind == "payload":
        return dict(kind=kind, fraction=float(rng.uniform(-r.payload_fraction, r.payload_fraction)))
    if kind == "q_noise":
        return dict(kind=kind, std_rad=float(rng.uniform(0.0, r.q_noise_rad)), seed=int(rng.integers(2**31)))
    if kind == "q_glitch":
        return dict(kind=kind, joint=int(rng.integers(timing.joints)), t_s=float(rng.uniform(0.0, timing.run_s)),
                    value_rad=float(rng.choice([-1.0, 1.0]) * _log_uniform(rng, *r.q_glitch_rad)))
    raise ValueError(f"unknown perturbation kind {kind!r}; known: {', '.join(KINDS)}")


def draw_mixed(rng: np.random.Generator, timing: Timing, r: Ranges = Ranges(), k_min: int = 2,
               k_max: int = 5) -> list[dict]:
    """Several kinds at once: k_min..k_max distinct kinds, each drawn from its range."""
    k = int(rng.integers(k_min, k_max + 1))
    kinds = sorted(rng.choice(len(KINDS), size=k, replace=False).tolist())
    return [draw(KINDS[i], rng, timing, r) for i in kinds]


class AfterPhase(Perturbation):
    """A time-triggered hook (its attribute t) armed when the phase `after` ends: t = that end + offset;
    never fires before. `arm(record)` is called with each runner PhaseRecord."""

    def __init__(self, inner: Perturbation, after: str, offset: float):
        self.inner, self.after, self.offset = inner, after, float(offset)
        self.inner.t = math.inf
        self.armed_at: float | None = None

    def arm(self, record) -> None:
        if record.name == self.after and self.armed_at is None:
            self.armed_at = record.t_end + self.offset
            self.inner.t = self.armed_at

    def on_reset(self, plant) -> None:
        self.inner.on_reset(plant)
        self.inner.t, self.armed_at = math.inf, None

    def on_measure(self, plant, m):
        return self.inner.on_measure(plant, m)

    def on_apply(self, plant, tau):
        return self.inner.on_apply(plant, tau)

    def acts_on_torque(self) -> bool:
        return perturb.acts_on_torque(self.inner)


def realize(draws: list[dict]) -> tuple[dict, list[Perturbation]]:
    """(SceneParams changes, plant perturbations) of the drawn perturbations. Measurement hooks run in
    the order a sensor chain would apply them: encoder noise and glitch, F/T faults, then the latency."""
    scene, hooks, late = {}, [], []
    for d in draws:
        k = d["kind"]
        if k == "table_height":
            scene["table_height_offset"] = d["offset_m"]
        elif k == "stiffness":
            scene["stiffness_scale"] = d["scale"]
        elif k == "friction":
            scene["friction_scale"] = d["scale"]
        elif k == "object_mass":
            scene["object_mass_scale"] = d["scale"]
        elif k == "ft_drift":
            rate = np.r_[np.asarray(d["direction"]) * d["drift_N"] / d["over_s"], 0.0, 0.0, 0.0]
            hooks.append(FTBiasDrift(rate))
        elif k == "ft_noise":
            hooks.append(FTNoiseScale(d["scale"], seed=d["seed"]))
        elif k == "ft_dropout":
            hooks.append(AfterPhase(FTDropout(0.0, d["duration_s"], d["mode"]), WINDOWS[d["phase"]], d["offset_s"]))
        elif k == "latency":
            late.append(ExtraLatency(d["samples"]))
        elif k == "payload":
            hooks.append(PayloadError(d["fraction"]))
        elif k == "q_noise":
            hooks.insert(0, QNoise(d["std_rad"], seed=d["seed"]))
        elif k == "q_glitch":
            hooks.insert(0, QGlitch(d["t_s"], d["joint"], d["value_rad"]))
        else:
            raise ValueError(f"unknown perturbation kind {k!r}; known: {', '.join(KINDS)}")
    return scene, hooks + late


def describe(d: dict) -> str:
    """One short line per draw (tables and plot titles)."""
    k = d["kind"]
    text = {"table_height": lambda: f"table {d['offset_m'] * 1000:+.1f} mm",
            "stiffness": lambda: f"stiffness x{d['scale']:.2f}",
            "friction": lambda: f"friction x{d['scale']:.2f}",
            "object_mass": lambda: f"object mass x{d['scale']:.2f}",
            "ft_drift": lambda: f"F/T drift {d['drift_N']:.2f} N",
            "ft_noise": lambda: f"F/T noise x{d['scale']:.1f}",
            "ft_dropout": lambda: f"F/T dropout {d['mode']} in {d['phase']} +{d['offset_s']:.2f} s",
            "latency": lambda: f"latency +{d['samples']}",
            "payload": lambda: f"payload {d['fraction'] * 100:+.1f} %",
            "q_noise": lambda: f"q noise {d['std_rad']:.1e} rad",
            "q_glitch": lambda: f"q{d['joint'] + 1} glitch {d['value_rad']:.0e} rad at {d['t_s']:.1f} s"}
    return text[k]()
