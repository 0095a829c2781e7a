"""Rosin, a physically modelled bowed string, from Python (docs/python.md).

- :func:`render`, :func:`render_midi`: scores and MIDI files to numpy audio and a probe
  DataFrame, the same samples ``rosin render`` writes;
- :class:`Engine`: the real-time engine block by block, controls as arrays;
- playability formulas over numpy arrays: :func:`schelleng_fmin`, :func:`schelleng_fmax`,
  :func:`wedge_apex_beta`, :func:`minforce` (Eqs. 4, 5, 11), :func:`bridge_admittance`,
  :func:`bow_admittance`, :func:`qfactors`, :func:`string_params`;
- studies as DataFrames: :func:`guettler`, :func:`schelleng`, :func:`attacks` (all cores,
  the GIL released, Ctrl-C stops them); :mod:`rosin.dask` runs them on a Dask cluster;
- :func:`read_study_csv`: a CLI study CSV (and its ``.csv.json`` metadata) as a DataFrame.

Errors are :class:`RosinError` (a ``ValueError``): :class:`ScoreError` for a score or
MIDI file (``str(e)`` is the CLI's ``FILE:LINE: key `x`: message``), :class:`StudyError`
for a bad argument.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import _rosin
from ._rosin import RosinError, ScoreError, StudyError
from ._studies import CLASSES, Plan, attack_targets, attacks_plan, guettler_plan, schelleng_plan
from ._csv import read_study_csv, read_study_metadata

__version__ = _rosin.__version__

__all__ = [
    "CLASSES",
    "Engine",
    "Player",
    "Rendered",
    "RosinError",
    "ScoreError",
    "StudyError",
    "attacks",
    "bow_admittance",
    "bridge_admittance",
    "guettler",
    "minforce",
    "qfactors",
    "read_study_csv",
    "read_study_metadata",
    "render",
    "render_midi",
    "schelleng",
    "schelleng_fmax",
    "schelleng_fmin",
    "string_params",
    "wedge_apex_beta",
]


@dataclasses.dataclass
class Rendered:
    """A render: ``audio`` (float32; mono ``(n,)`` for a research score, stereo ``(n, 2)``
    for a performed score or MIDI file), ``probes`` (a DataFrame with one row per sample:
    time_s, bridge_force_n, string_velocity_at_bow_mps, friction_force_n, stuck,
    temperature_k (NaN without a thermal friction law); None
    when not asked for), ``sample_rate_hz``, ``latency_samples`` and ``kind``
    (``"research"`` or ``"performed"``)."""

    audio: np.ndarray
    probes: Optional[pd.DataFrame]
    sample_rate_hz: float
    latency_samples: int
    kind: str


def _rendered(d: Dict[str, Any]) -> Rendered:
    probes = d["probes"]
    return Rendered(
        audio=d["audio"],
        probes=None if probes is None else pd.DataFrame(probes),
        sample_rate_hz=float(d["sample_rate_hz"]),
        latency_samples=int(d["latency_samples"]),
        kind=d["kind"],
    )


ScoreLike = Union[str, "os.PathLike[str]", Dict[str, Any]]


def render(score: ScoreLike, *, probes: bool = True) -> Rendered:
    """Render a score (docs/score-format.md) as ``rosin render`` does.

    ``score`` is a path (``str`` ending in ``.toml`` or naming a file, or a
    ``pathlib.Path``), TOML text (shown as ``<string>`` in error messages) or a dict of
    the same tables (shown as ``<dict>``). A malformed score raises :class:`ScoreError`
    with the CLI's ``FILE:LINE: key `x`: message``.
    """
    if isinstance(score, dict):
        text = _rosin.dict_to_toml(score)
        return _rendered(_rosin.render_score("<dict>", text, probes))
    if isinstance(score, os.PathLike):
        return _rendered(_rosin.render_score(os.fspath(score), None, probes))
    if not isinstance(score, str):
        raise TypeError("score: a path, TOML text or a dict")
    is_path = "\n" not in score and (score.endswith(".toml") or os.path.isfile(score))
    if is_path:
        return _rendered(_rosin.render_score(score, None, probes))
    return _rendered(_rosin.render_score("<string>", score, probes))


def render_midi(
    path: Union[str, "os.PathLike[str]"],
    *,
    strings: str = "cello",
    body: Union[str, Sequence[Sequence[float]], None] = None,
    friction: str = "friction-curve",
    output_mode: Optional[str] = None,
    sample_rate: float = 48000.0,
    tail_s: float = 2.0,
    impulse_response: Optional[Union[str, "os.PathLike[str]"]] = None,
    probes: bool = False,
) -> Rendered:
    """Render a standard MIDI file through the Player, as ``rosin render FILE.mid`` with
    ``--strings``, ``--body`` (default cello), ``--friction``, ``--output-mode`` (default
    radiated, stereo), ``--sample-rate``, ``--tail-s`` and ``--impulse-response``."""
    ir = None if impulse_response is None else os.fspath(impulse_response)
    return _rendered(
        _rosin.render_midi(
            os.fspath(path),
            strings=strings,
            body=body,
            friction=friction,
            output_mode=output_mode,
            sample_rate=sample_rate,
            tail_s=tail_s,
            impulse_response=ir,
            probes=probes,
        )
    )


def _f64(*arrays: Any) -> "tuple[tuple[np.ndarray, ...], tuple[int, ...]]":
    """Broadcast to one shape; the flat contiguous float64 arrays and the shape."""
    b = np.broadcast_arrays(*[np.asarray(a, dtype=np.float64) for a in arrays])
    shape = b[0].shape
    return tuple(np.ascontiguousarray(x).ravel() for x in b), shape


class Engine:
    """The engine of the plugin and the offline renderer, driven block by block.

    ``Engine(strings="cello", body="rigid", friction="friction-curve",
    friction_curve="fc-h", sample_rate=48000, stiffness=True, finger_stopped=False,
    torsion=False, smoothing_ms=0.0, block=32)``. :meth:`process` takes one control value
    per output sample (scalars broadcast); each block of at most ``block`` samples uses
    the values at its last sample as targets, which the engine ramps to (as the renderer
    does). The state carries over from call to call.
    """

    def __init__(self, **config: Any) -> None:
        self._engine = _rosin.Engine(**config)

    @property
    def sample_rate_hz(self) -> float:
        return self._engine.sample_rate_hz

    @property
    def internal_rate_hz(self) -> float:
        return self._engine.internal_rate_hz

    @property
    def latency_samples(self) -> int:
        return self._engine.latency_samples

    @property
    def reset_events(self) -> int:
        return self._engine.reset_events

    def reset(self) -> None:
        """Strings at rest, bow lifted."""
        self._engine.reset()

    def process(
        self,
        bow_force_n: Any,
        bow_speed_mps: Any,
        beta: Any = 0.1,
        pitch_hz: Any = 0.0,
        *,
        samples: Optional[int] = None,
        string: int = 0,
        probes: bool = True,
    ) -> pd.DataFrame:
        """Bow string ``string`` (0 = lowest) with per-sample controls (N, m/s, β, Hz;
        pitch 0 = open; the other strings are lifted) for ``samples`` samples (default:
        the controls' length). One row per sample: bridge_force_n (the force on the
        bridge, N) and, with ``probes``, string_velocity_at_bow_mps (the string's velocity
        at the bow point), friction_force_n, stuck, temperature_k (NaN without a thermal
        friction law)."""
        (f, v, b, p), shape = _f64(bow_force_n, bow_speed_mps, beta, pitch_hz)
        if samples is not None:
            if len(shape) == 0 or f.size == 1:
                f, v, b, p = (np.full(samples, x[0]) for x in (f, v, b, p))
            elif f.size != samples:
                raise StudyError(f"samples={samples} but the controls have {f.size} values")
        elif len(shape) == 0:
            raise StudyError("give samples= when every control is a scalar")
        return pd.DataFrame(self._engine.process(f, v, b, p, string=string, probes=probes))


class Player:
    """The plugin's instrument (performer, engine, output stage) played by events, as
    ``rosin render FILE.mid`` plays a MIDI file.

    ``Player(strings="cello", body="cello", friction="friction-curve", sample_rate=48000,
    output_mode="radiated")`` (the plugin's musician defaults otherwise; building it
    calibrates the finger correction, about a second). :meth:`process` plays a number of
    samples with events given as tuples, ``sample`` counting from the start of the call:
    ``("note_on", sample, key, velocity 0..1)``, ``("note_off", sample, key)``,
    ``("cc", sample, number, value 0..1)``, ``("pitch_bend", sample, value -1..1)``,
    ``("pressure", sample, value 0..1)``. The state carries over from call to call.
    """

    def __init__(self, **config: Any) -> None:
        self._player = _rosin.Player(**config)

    @property
    def sample_rate_hz(self) -> float:
        return self._player.sample_rate_hz

    def process(
        self, samples: int, events: Sequence[tuple] = (), *, probes: bool = False
    ) -> "tuple[np.ndarray, Optional[pd.DataFrame]]":
        """Play ``samples`` samples: (stereo float32 audio ``(samples, 2)``, the probes as
        a DataFrame or None)."""
        d = self._player.process(int(samples), [tuple(e) for e in events], probes=probes)
        p = d["probes"]
        return d["audio"], (None if p is None else pd.DataFrame(p))


def schelleng_fmin(bow_speed_mps: Any, z0_kg_s: Any, r_kg_s: Any, beta: Any, dmu: Any = 0.5) -> np.ndarray:
    """Schelleng's minimum bow force for a resistive bridge R, Eq. 3, N (broadcast):
    F_min = v_b Z_0² / (2 R β² Δμ)."""
    (a, b, c, d, e), shape = _f64(bow_speed_mps, z0_kg_s, r_kg_s, beta, dmu)
    return _rosin.schelleng_fmin(a, b, c, d, e).reshape(shape)


def schelleng_fmax(bow_speed_mps: Any, z0_kg_s: Any, beta: Any, dmu: Any = 0.5) -> np.ndarray:
    """Schelleng's maximum bow force, Eq. 4, N (broadcast): F_max = 2 v_b Z_0 / (β Δμ)."""
    (a, b, d, e), shape = _f64(bow_speed_mps, z0_kg_s, beta, dmu)
    return _rosin.schelleng_fmax(a, b, d, e).reshape(shape)


def wedge_apex_beta(z0_kg_s: Any, r_kg_s: Any) -> np.ndarray:
    """The apex of Schelleng's playable wedge, β = Z_0/(4R) (broadcast)."""
    (a, b), shape = _f64(z0_kg_s, r_kg_s)
    return _rosin.wedge_apex(a, b).reshape(shape)


def minforce(
    f0_hz: Any,
    *,
    strings: str = "cello",
    string: str = "C",
    body: Union[str, Sequence[Sequence[float]]] = "wolf",
    beta: float = 1.0 / 9.21,
    bow_speed_mps: float = 0.05,
    dmu: float = 0.5,
    sympathetic: Sequence[str] = (),
) -> pd.DataFrame:
    """Minimum bow force of Woodhouse's Eq. 5 and Mansour's Eq. 11 and Schelleng's
    maximum, Eq. 4, against the played note ``f0_hz`` (any array; the string is stopped
    to sound each note), as ``rosin minforce`` (seed Figs. 5, 10b). Columns: f0_hz,
    fmin_eq5_n, fmin_eq11_n, fmax_n, brace_eq5_s_kg, brace_eq11_s_kg."""
    (f,), _ = _f64(f0_hz)
    d = _rosin.minforce(
        f,
        strings=strings,
        string=string,
        body=body,
        beta=beta,
        bow_speed_mps=bow_speed_mps,
        dmu=dmu,
        sympathetic=list(sympathetic),
    )
    return pd.DataFrame(d)


def bridge_admittance(
    freq_hz: Any,
    *,
    body: Union[str, Sequence[Sequence[float]]] = "cello",
    strings: str = "cello",
    sympathetic: Sequence[str] = (),
) -> np.ndarray:
    """The bridge admittance Y(f) of ``body`` (a preset or ``(freq_hz, q, mass_kg)``
    modes), complex, s/kg, e^{+iωt} convention (Re Y ≥ 0); with ``sympathetic`` open
    strings on the bridge (Eq. 17). Same shape as ``freq_hz``."""
    (f,), shape = _f64(freq_hz)
    y = _rosin.bridge_admittance(f, body=body, strings=strings, sympathetic=list(sympathetic))
    return y.reshape(shape)


def bow_admittance(
    freq_hz: Any,
    *,
    strings: str = "cello",
    string: str = "D",
    body: Union[str, Sequence[Sequence[float]]] = "cello",
    beta: float = 0.1,
    stop_at_hz: Optional[float] = None,
) -> pd.DataFrame:
    """Bowing-point admittances (complex, s/kg) of ``string`` stopped to ``stop_at_hz``
    (default open) at ``beta``: columns freq_hz, y_bridge (Eq. 12), y_tb (Eq. 9), y_t
    (Eq. 10) and y_r (Eq. 16, lossless torsion)."""
    (f,), _ = _f64(freq_hz)
    d = _rosin.bow_admittance(
        f, strings=strings, string=string, body=body, beta=beta, stop_at_hz=stop_at_hz
    )
    return pd.DataFrame({"freq_hz": f, **d})


def qfactors(
    *,
    strings: str = "cello",
    string: str = "D",
    body: Union[str, Sequence[Sequence[float]]] = "cello",
    num_modes: int = 15,
    stop_at_hz: Optional[float] = None,
) -> pd.DataFrame:
    """Per-mode Q-factors of ``string`` as ``rosin qfactors --finger-stopped`` (seed 000
    Fig. 22): n, freq_hz, q_rigid, q_with_body, q_body, q_finger_stopped_rigid,
    q_finger_stopped_with_body, eta_body."""
    return pd.DataFrame(
        _rosin.qfactors(
            strings=strings, string=string, body=body, num_modes=num_modes, stop_at_hz=stop_at_hz
        )
    )


def string_params(strings: str = "cello", string: str = "D") -> Dict[str, Any]:
    """The data of one string: name, open_freq_hz, z0_kg_s, wave_speed_mps,
    open_length_m, torsion_impedance_kg_s, torsion_speed_mps."""
    return dict(_rosin.string_params(strings, string))


def _run(plan: Plan, threads: int) -> pd.DataFrame:
    return plan.frame(plan.compute(None, threads))


def guettler(*, threads: int = 0, **kwargs: Any) -> pd.DataFrame:
    """A Guettler diagram (bow acceleration × bow force, each cell a transient from rest),
    as ``rosin guettler``: ``accel`` and ``force`` are ``FROM:TO:COUNT`` strings (spaced
    as the CLI) or arrays of points; ``beta`` (0.0899), ``pitch_hz`` (open),
    ``duration_s`` (0.25), ``gesture`` (guettler, modified, force-onset),
    ``final_speed_mps``, ``rise_time_s``, ``settle_periods`` (10), and the instrument:
    ``strings`` (cello), ``string`` (D), ``body`` (cello), ``friction``
    (friction-curve), ``friction_curve``, ``contact_law``, ``contact_area_scale``,
    ``aspect_ratio``, ``rosin_thickness_m``, ``finger_stopped``, ``stiffness``,
    ``torsion``, ``bow_hair`` (off, ribbon, ribbon:F, ribbon:F:X, resistive:R: the CLI's
    ``--bow-hair``), ``contact_memory`` (capped, growing), ``rate``.

    One row per cell, in the CLI's order (accel outer, force inner): accel_mps2 (or
    bow_speed_mps), force_n, class (categorical), transient_periods, first_slip_s,
    simulated_s (NaN where none). ``df.attrs``: kind, params, cells (the metadata of the
    CLI's ``OUT.csv.json``). ``threads`` = 0 uses every core; Ctrl-C raises
    KeyboardInterrupt.
    """
    return _run(guettler_plan(**kwargs), threads)


def schelleng(*, threads: int = 0, **kwargs: Any) -> pd.DataFrame:
    """A Schelleng diagram (log β × log bow force from primed Helmholtz motion), as
    ``rosin schelleng``: ``beta`` ("0.016:0.19:20", log-spaced), ``force``
    ("0.05:11:30"), ``notes`` (None: the open string; a ``START:STEP:COUNT`` string or an
    array of Hz), ``bow_speed_mps`` (0.05), ``prime_periods``, ``discard_periods``,
    ``analyse_periods`` and the instrument options of :func:`guettler`. Rows: f0_hz,
    beta, force_n, class, sawtoothness, pitch_cents."""
    return _run(schelleng_plan(**kwargs), threads)


def attacks(*, threads: int = 0, **kwargs: Any) -> pd.DataFrame:
    """The instrument's attacks through the player, as ``rosin attacks``: ``notes`` (MIDI
    keys or names; default the CLI's 17), ``velocities`` (32, 80, 120), ``betas`` (0.1,),
    ``transitions`` (detached, legato, bow-change), ``rate``, ``strings``, ``body``,
    ``note_s``, ``lead_s``, ``friction`` (friction-curve, thermal-original,
    thermal-enhanced), ``bow_hair``, ``contact_memory`` (as :func:`guettler`). Rows:
    transition, key, velocity, beta, string (empty on none), freq_hz,
    first_slip_ms, steady_ms, class, loudness_lkfs, peak_dbfs, first_slip_target_ms,
    steady_target_ms."""
    return attack_targets(_run(attacks_plan(**kwargs), threads))
