"""Study plans: the cells of a Guettler, Schelleng or attack study in the CLI's fixed
order, the arguments of the Rust cell runner, and the DataFrame of the results.

A plan is plain data (numpy arrays, dicts, strings), so it pickles: ``rosin.dask`` sends
it to the workers with a slice of cell indices and joins the results by index.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _rosin

#: The motion classes, in the CLI's order (docs/physics.md §6.2).
CLASSES = ["helmholtz", "multiple-slip", "raucous", "decaying"]

Axis = Union[str, float, Sequence[float], np.ndarray]


def _axis(values: Axis, log: bool) -> "tuple[np.ndarray, Optional[str]]":
    """The points of an axis and its CLI spec: a ``FROM:TO:COUNT`` string (spaced as the
    CLI spaces it), one number, or the points themselves (spec None)."""
    if isinstance(values, str):
        pts = _rosin.range_log(values) if log else _rosin.range_linear(values)
        return pts, values
    arr = np.atleast_1d(np.asarray(values, dtype=np.float64))
    if arr.ndim != 1 or arr.size == 0:
        raise _rosin.StudyError("an axis is a range string, a number or a 1-D list of points")
    if arr.size == 1:
        return arr, _rosin.fmt_num(float(arr[0]))
    return arr, None


def _shown(spec: Optional[str], pts: np.ndarray) -> str:
    return spec if spec is not None else "[" + ",".join(_rosin.fmt_num(float(x)) for x in pts) + "]"


@dataclasses.dataclass
class Plan:
    """One study: its cells (key columns, in order), how to run a slice of them, and
    the metadata the result carries (``DataFrame.attrs``)."""

    kind: str
    func: str
    instrument: Optional[Dict[str, Any]]
    keys: Dict[str, np.ndarray]
    kwargs: Dict[str, Any]
    params: List["tuple[str, str]"]

    @property
    def cells(self) -> int:
        return len(next(iter(self.keys.values())))

    def compute(self, index: Optional[np.ndarray] = None, threads: int = 0) -> Dict[str, Any]:
        """Run the cells at ``index`` (all by default) with ``threads`` threads (0: all
        cores); the result columns, in ``index`` order."""
        idx = np.arange(self.cells) if index is None else np.asarray(index, dtype=np.int64)
        cols = [self.keys[k][idx] for k in self.keys]
        if self.kind == "attacks":
            cols = [c.tolist() for c in cols]
        else:
            cols = [np.ascontiguousarray(c, dtype=np.float64) for c in cols]
        pre = [dict(self.instrument)] if self.instrument is not None else []
        fn = getattr(_rosin, self.func)
        return fn(*pre, *cols, threads=threads, **self.kwargs)

    def frame(self, results: Dict[str, Any], index: Optional[np.ndarray] = None) -> pd.DataFrame:
        """The DataFrame of ``results`` (for the cells at ``index``, all by default):
        the key columns, then the result columns; ``attrs`` hold the study's parameters."""
        idx = np.arange(self.cells) if index is None else np.asarray(index)
        data: Dict[str, Any] = {k: v[idx] for k, v in self.keys.items()}
        for k, v in results.items():
            data[k] = v
        df = pd.DataFrame(data)
        df["class"] = pd.Categorical(df["class"], categories=CLASSES)
        # The metadata of the CLI's sidecar (``OUT.csv.json``) for the same study.
        df.attrs.update({"kind": self.kind, "params": dict(self.params), "cells": self.cells})
        return df


def guettler_plan(
    *,
    accel: Axis = "0.1:3.0:50",
    force: Axis = "0.1:3.0:50",
    beta: float = 0.0899,
    pitch_hz: Optional[float] = None,
    duration_s: float = 0.25,
    gesture: str = "guettler",
    final_speed_mps: float = 0.2,
    rise_time_s: float = 0.02,
    settle_periods: int = 10,
    **instrument: Any,
) -> Plan:
    """The plan of :func:`rosin.guettler` (same arguments)."""
    xs, xspec = _axis(accel, log=False)
    fs, fspec = _axis(force, log=False)
    pairs = _rosin.resolve_instrument(dict(instrument), beta, pitch_hz)
    params = list(pairs)
    open_hz = _rosin.string_params(instrument.get("strings", "cello"), instrument.get("string", "D"))[
        "open_freq_hz"
    ]
    pitch = open_hz if pitch_hz is None else pitch_hz
    g = gesture.lower()
    params += [
        ("beta", _rosin.fmt_num(beta)),
        ("pitch-hz", _rosin.fmt_num(pitch)),
        ("accel", _shown(xspec, xs)),
        ("force", _shown(fspec, fs)),
        ("duration", _rosin.fmt_num(duration_s)),
        ("gesture", g),
    ]
    if g == "modified":
        params.append(("final-speed-mps", _rosin.fmt_num(final_speed_mps)))
    elif g == "force-onset":
        params.append(("rise-time-s", _rosin.fmt_num(rise_time_s)))
    params.append(("settle-periods", str(settle_periods)))
    x_name = "bow_speed_mps" if g == "force-onset" else "accel_mps2"
    # x outer, force inner: the CLI's cell order.
    keys = {x_name: np.repeat(xs, len(fs)), "force_n": np.tile(fs, len(xs))}
    kwargs = dict(
        beta=beta,
        pitch_hz=pitch_hz,
        duration_s=duration_s,
        gesture=gesture,
        final_speed_mps=final_speed_mps,
        rise_time_s=rise_time_s,
        settle_periods=settle_periods,
    )
    return Plan("guettler", "guettler_cells", dict(instrument), keys, kwargs, params)


def schelleng_plan(
    *,
    beta: Axis = "0.016:0.19:20",
    force: Axis = "0.05:11:30",
    notes: Union[None, str, Sequence[float]] = None,
    bow_speed_mps: float = 0.05,
    prime_periods: int = 10,
    discard_periods: int = 20,
    analyse_periods: int = 10,
    **instrument: Any,
) -> Plan:
    """The plan of :func:`rosin.schelleng` (same arguments)."""
    bs, bspec = _axis(beta, log=True)
    fs, fspec = _axis(force, log=True)
    if notes is None:
        nspec = None
        ns = None
    elif isinstance(notes, str):
        nspec, ns = notes, _rosin.notes(notes)
    else:
        ns = np.atleast_1d(np.asarray(notes, dtype=np.float64))
        nspec = _shown(None, ns)
    highest = None if ns is None else float(ns.max())
    pairs = _rosin.resolve_instrument(dict(instrument), float(bs.min()), highest)
    resolved = dict(instrument)
    resolved["rate"] = float(dict(pairs)["rate"])
    if ns is None:
        open_hz = _rosin.string_params(
            instrument.get("strings", "cello"), instrument.get("string", "D")
        )["open_freq_hz"]
        ns = np.array([open_hz])
        nspec = f"{_rosin.fmt_num(open_hz)}:0:1"
    params = list(pairs) + [
        ("bow-speed", _rosin.fmt_num(bow_speed_mps)),
        ("beta", _shown(bspec, bs)),
        ("force", _shown(fspec, fs)),
        ("notes", nspec),
        ("prime-periods", str(prime_periods)),
        ("discard-periods", str(discard_periods)),
        ("analyse-periods", str(analyse_periods)),
    ]
    # f0, then β, then force: the CLI's cell order.
    nb, nf = len(bs), len(fs)
    keys = {
        "f0_hz": np.repeat(ns, nb * nf),
        "beta": np.tile(np.repeat(bs, nf), len(ns)),
        "force_n": np.tile(fs, len(ns) * nb),
    }
    kwargs = dict(
        bow_speed_mps=bow_speed_mps,
        prime_periods=prime_periods,
        discard_periods=discard_periods,
        analyse_periods=analyse_periods,
    )
    return Plan("schelleng", "schelleng_cells", resolved, keys, kwargs, params)


def attacks_plan(
    *,
    notes: Optional[Sequence[Union[int, str]]] = None,
    velocities: Sequence[int] = (32, 80, 120),
    betas: Sequence[float] = (0.1,),
    transitions: Sequence[str] = ("detached", "legato", "bow-change"),
    rate: float = 48000.0,
    strings: str = "cello",
    body: str = "cello",
    note_s: float = 0.8,
    lead_s: float = 0.6,
    friction: str = "friction-curve",
    bow_hair: str = "off",
    contact_memory: str = "capped",
) -> Plan:
    """The plan of :func:`rosin.attacks` (same arguments)."""
    keys_ = [_midi_key(k) for k in (_rosin.DEFAULT_ATTACK_KEYS if notes is None else notes)]
    vel = [int(v) for v in velocities]
    bet = [float(b) for b in betas]
    tr = [str(t).lower() for t in transitions]
    # transition, then β, then velocity, then key: the CLI's order.
    rows = [(t, k, v, b) for t in tr for b in bet for v in vel for k in keys_]
    keys = {
        "transition": np.array([r[0] for r in rows], dtype=object),
        "key": np.array([r[1] for r in rows], dtype=np.int64),
        "velocity": np.array([r[2] for r in rows], dtype=np.int64),
        "beta": np.array([r[3] for r in rows], dtype=np.float64),
    }
    params = [
        ("notes", ",".join(str(k) for k in keys_)),
        ("velocities", ",".join(str(v) for v in vel)),
        ("betas", ",".join(_rosin.fmt_num(b) for b in bet)),
        ("transitions", ",".join(tr)),
        ("strings", strings.lower()),
        ("body", body.lower()),
        ("rate", _rosin.fmt_num(rate)),
        ("note-s", _rosin.fmt_num(note_s)),
        ("lead-s", _rosin.fmt_num(lead_s)),
    ]
    # As the CLI: only when not at the defaults.
    if friction.lower() != "friction-curve":
        params.append(("friction", friction.lower()))
    if bow_hair.lower() != "off":
        params.append(("bow-hair", bow_hair.lower()))
    if contact_memory.lower() != "capped":
        params.append(("contact-memory", contact_memory.lower()))
    kwargs = dict(
        rate=rate, strings=strings, body=body, note_s=note_s, lead_s=lead_s,
        friction=friction, bow_hair=bow_hair, contact_memory=contact_memory,
    )
    return Plan("attacks", "attacks_cells", None, keys, kwargs, params)


def _midi_key(k: Union[int, str]) -> int:
    if isinstance(k, (int, np.integer)):
        if not 0 <= int(k) <= 127:
            raise _rosin.StudyError(f"note {k}: outside MIDI 0..=127")
        return int(k)
    return _rosin.note_to_midi(str(k))


def attack_targets(df: pd.DataFrame) -> pd.DataFrame:
    """Add the attack targets of ``rosin attacks`` (first slip within max(15 ms, 1.5
    periods), steady within max(60 ms, 4 periods))."""
    period_ms = 1000.0 / df["freq_hz"]
    df["first_slip_target_ms"] = np.maximum(15.0, 1.5 * period_ms)
    df["steady_target_ms"] = np.maximum(60.0, 4.0 * period_ms)
    return df
