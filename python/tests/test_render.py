"""rosin.render / render_midi / Engine against `rosin render`: the same samples, and the
CLI's error messages."""

import numpy as np
import pandas as pd
import pytest

import rosin
from conftest import EXACT, ROOT, read_wav_f32, run_cli

PERFORMED = """\
sample_rate = 48000
duration_s = 0.5
tail_s = 0.2
[instrument]
strings = "cello"
body = "cello"
[[notes]]
start_s = 0.0
end_s = 0.3
pitch = "D3"
velocity = 0.7
[[notes]]
start_s = 0.3
end_s = 0.5
pitch = "G2"
velocity = 0.45
"""


def test_research_score_equals_the_cli_wav_and_probes(tmp):
    score = ROOT / "examples" / "helmholtz_d3.toml"
    run_cli("render", score, "-o", tmp / "a.wav", "--probes", tmp / "a.csv")
    wav, rate = read_wav_f32(tmp / "a.wav")
    r = rosin.render(score)
    assert r.kind == "research" and r.sample_rate_hz == rate
    assert r.audio.dtype == np.float32 and r.audio.shape == wav.shape
    np.testing.assert_array_equal(r.audio, wav)
    assert np.abs(wav).max() > 0.01  # not a silent pass
    cli = pd.read_csv(tmp / "a.csv", **EXACT)
    assert list(cli.columns) == list(r.probes.columns)
    for col in ["bridge_force_n", "string_velocity_at_bow_mps", "friction_force_n", "temperature_k"]:
        np.testing.assert_array_equal(r.probes[col].to_numpy(), cli[col].to_numpy(), err_msg=col)
    np.testing.assert_array_equal(r.probes["stuck"].to_numpy(), cli["stuck"].to_numpy() == 1)
    np.testing.assert_allclose(r.probes["time_s"], cli["time_s"], atol=5e-10)


def test_the_same_score_as_text_path_and_dict(tmp):
    text = (ROOT / "examples" / "helmholtz_d3.toml").read_text()
    import tomllib

    by_path = rosin.render(str(ROOT / "examples" / "helmholtz_d3.toml"), probes=False)
    by_text = rosin.render(text, probes=False)
    by_dict = rosin.render(tomllib.loads(text), probes=False)
    np.testing.assert_array_equal(by_text.audio, by_path.audio)
    np.testing.assert_array_equal(by_dict.audio, by_path.audio)
    assert by_path.probes is None


def test_performed_score_equals_the_cli_stereo_wav(tmp):
    (tmp / "p.toml").write_text(PERFORMED)
    run_cli("render", tmp / "p.toml", "-o", tmp / "p.wav")
    wav, _ = read_wav_f32(tmp / "p.wav")
    r = rosin.render(tmp / "p.toml", probes=False)
    assert r.kind == "performed" and r.audio.shape == wav.shape and wav.shape[1] == 2
    np.testing.assert_array_equal(r.audio, wav)
    assert np.abs(wav).max() > 1e-3


def _smf(path):
    """A one-track MIDI file: D3 (50) at velocity 100 for half a second (480 ticks per
    beat at 120 bpm)."""
    events = bytes([0x00, 0x90, 50, 100]) + bytes([0x83, 0x60, 0x80, 50, 0]) + bytes([0x00, 0xFF, 0x2F, 0x00])
    header = b"MThd" + (6).to_bytes(4, "big") + (0).to_bytes(2, "big") + (1).to_bytes(2, "big") + (480).to_bytes(2, "big")
    track = b"MTrk" + len(events).to_bytes(4, "big") + events
    path.write_bytes(header + track)


def test_midi_equals_the_cli(tmp):
    _smf(tmp / "n.mid")
    run_cli("render", tmp / "n.mid", "-o", tmp / "n.wav", "--tail-s", "0.3", "--body", "wolf")
    wav, _ = read_wav_f32(tmp / "n.wav")
    r = rosin.render_midi(tmp / "n.mid", tail_s=0.3, body="wolf")
    np.testing.assert_array_equal(r.audio, wav)
    assert np.abs(wav).max() > 1e-3


@pytest.mark.parametrize(
    "text",
    [
        'sample_rate = 48000\nduration_s = 1.0\n[controls]\nbow_force_n = "x"\n',
        "sample_rate = 48000\nduration_s = 1.0\n\n[[notes]]\nstart_s = 0.0\nend_s = 0.5\npitch = \"Q9\"\n[controls]\nbow_force_n = 1\n",
        "sample_rate = 48000\nduration_s = [1\n",
    ],
)
def test_a_malformed_score_raises_the_cli_message(tmp, text):
    path = tmp / "bad.toml"
    path.write_text(text)
    cli = run_cli("render", path, "-o", tmp / "bad.wav", check=False)
    assert cli.returncode == 2 and not (tmp / "bad.wav").exists()
    with pytest.raises(rosin.ScoreError) as err:
        rosin.render(path)
    assert cli.stderr.strip() == f"error: {err.value}"
    assert err.value.path == str(path) and err.value.line is not None
    assert str(err.value).startswith(f"{path}:{err.value.line}: ")
    # The same text given as a string names `<string>` and the same line.
    with pytest.raises(rosin.ScoreError) as err2:
        rosin.render(text)
    assert err2.value.line == err.value.line and str(err2.value).startswith("<string>:")
    assert isinstance(err.value, ValueError)


def test_engine_blocks_equal_the_renderer():
    """A constant note through Engine.process in blocks of 32 with the renderer's
    settings is the render's bridge-force probe."""
    text = (
        'sample_rate = 48000\nduration_s = 0.3\ntuning = "exact-length"\n'
        '[instrument]\nbody = "cello"\n'
        '[[notes]]\nstart_s = 0.0\nend_s = 0.3\npitch = 146.83\nstring = "D"\n'
        "[controls]\nbow_force_n = 0.7\nbow_speed_mps = 0.1\nbeta = 0.1\n"
    )
    r = rosin.render(text)
    e = rosin.Engine(body="cello", block=32)
    n = len(r.audio)
    # In two calls: the state carries over.
    a = e.process(0.7, 0.1, 0.1, 146.83, samples=n // 2, string=2)
    b = e.process(0.7, 0.1, 0.1, 146.83, samples=n - n // 2, string=2)
    got = np.concatenate([a["bridge_force_n"], b["bridge_force_n"]])
    np.testing.assert_array_equal(got, r.probes["bridge_force_n"].to_numpy())
    assert e.reset_events == 0 and e.latency_samples > 0
    with pytest.raises(rosin.StudyError):
        e.process([0.7, -1.0], 0.1, 0.1, 0.0)


def test_player_events_equal_the_midi_render(tmp):
    """The Player played by the MIDI file's two events is `render_midi`, up to the end fade."""
    _smf(tmp / "n.mid")
    r = rosin.render_midi(tmp / "n.mid", tail_s=0.3, body="wolf")
    p = rosin.Player(body="wolf")
    n = len(r.audio)
    audio, probes = p.process(n, [("note_on", 0, 50, 100 / 127), ("note_off", 24000, 50)])
    assert probes is None and audio.shape == (n, 2)
    fade = int(0.05 * 48000)
    np.testing.assert_array_equal(audio[: n - fade], r.audio[: n - fade])
    # The state carries over: the next block rings on, and a bad event is refused.
    more, _ = p.process(480)
    assert np.abs(more).max() > 0
    with pytest.raises(rosin.StudyError):
        p.process(10, [("note_on", 20, 50, 0.5)])
