"""Re-tare with a drift estimate (issue 10): an F/T bias that drifts keeps moving after the re-tare, and
in contact the force loop regulates the drifted reading, so the true force is off by the drift since
the tare (0.6 N = 12 % of F_des after 11 s at 1 N per 17.6 s). In the air hold before the contact the
raw force reading is fitted by a line per axis (least squares over the window); a slope beyond
n_sigma of its standard error is a drift, kept (else 0); the bias is re-tared to the line's value at
the window's end (ft_calibration.retare) and then moved along the slope, every `every` ticks, through
set_params(theta_ft) until the task leaves the surface."""

from __future__ import annotations

import dataclasses

import numpy as np

from hicgen.tasks.blocks import Hic, Hold
from hicgen.tasks.contact import set_params
from hicgen.tasks.ft_calibration import retare
from hicgen.tasks.phases import Phase

KEY = "bias_drift"  # ctx.vars: dict(theta=theta at t0, t0, rate (3, N/s, S axes), next=tick time)


def line_fit(t: np.ndarray, w: np.ndarray, n_sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(value at t[-1], slope, slope standard error) per column of w (N, k) against t (N): least
    squares; slopes within n_sigma standard errors of 0 are 0 and the value is then the mean."""
    tc = t - t.mean()
    sxx = float(tc @ tc)
    mean = w.mean(axis=0)
    slope = tc @ (w - mean) / sxx
    resid = w - mean - np.outer(tc, slope)
    se = np.sqrt((resid**2).sum(axis=0) / max(1, len(t) - 2) / sxx)
    slope = np.where(np.abs(slope) > n_sigma * se, slope, 0.0)
    return mean + slope * tc[-1], slope, se


def retare_phase(p, n_sigma: float = 3.0):
    """Hold in the air for p.retare_time, fit the raw force reading, re-tare to the fit at the end and
    start the drift compensation (ctx.vars[KEY])."""
    def enter(ctx):
        ctx.vars["samples"] = []
        bits = ctx.rt.ctrl.status_bits
        ctx.vars["rejected"] = (1 << bits["Q_SAMPLE_REJECTED"]) | (1 << bits["FT_SAMPLE_REJECTED"])

    def collect(t, m, ctx):  # samples the runtime accepted; q as it used it (a glitched q is rejected there)
        if not ctx.d.status & ctx.vars["rejected"]:
            ctx.vars["samples"].append((ctx.t, ctx.d.q.copy(), m.w_meas.copy()))

    def apply(ctx):
        ts, qs, ws = zip(*ctx.vars["samples"])
        ts, ws = np.asarray(ts), np.asarray(ws)
        w_end, rate, se = line_fit(ts, ws[:, :3], n_sigma)
        w = np.r_[w_end, ws[:, 3:].mean(axis=0)]
        theta0 = np.asarray(ctx.rt.params["theta_ft"], float)
        theta = retare(theta0, ctx.setup.s_g(np.mean(qs, axis=0)), w, torque=p.retare_torque)
        ctx.results["retare"] = dict(bias_change=theta[4:10] - theta0[4:10], samples=len(ts), drift_rate=rate,
                                     drift_rate_se=se)
        ctx.vars[KEY] = dict(theta=theta, t0=float(ts[-1]), rate=rate, next=0.0)
        set_params(ctx, theta_ft=theta)

    return Phase("retare", Hic(Hold()), p.retare_time, {"free", "retare"}, on_enter=(enter,), on_tick=(collect,),
                 on_exit=(apply,))


def follow(every: int = 10):
    """on_tick hook: theta_ft's force bias = the re-tare's + rate (t - t0), set every `every` ticks
    while a drift was found."""

    def tick(t, m, ctx):
        s = ctx.vars.get(KEY)
        if s is None or ctx.t < s["next"]:
            return
        drifts = s.get("drifts")  # whether a drift was found, asked of the rate once
        if drifts is None:
            drifts = s["drifts"] = bool(s["rate"].any())
        if not drifts:
            return
        theta = s["theta"].copy()
        theta[4:7] += s["rate"] * (ctx.t - s["t0"])
        s["next"] = ctx.t + every * ctx.dt - 1e-12
        set_params(ctx, theta_ft=theta)
    return tick


def follows(phase, every: int = 10):
    """The phase with the drift compensation ticking."""
    return dataclasses.replace(phase, on_tick=phase.on_tick + (follow(every),))
