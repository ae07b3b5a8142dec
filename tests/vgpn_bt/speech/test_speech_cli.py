"""``vgpn listen`` and ``vgpn say`` through the real command entry point."""

from __future__ import annotations

import json
import shutil
import struct
import wave
from pathlib import Path

import numpy as np
import pytest

from vgpn_bt.cli import main
from vgpn_bt.speech.synthetic import FLITE_RMS, silence, speech_bounds

GOFORWARD_RAW = Path("/usr/share/pocketsphinx/test/data/goforward.raw")
WORLDS = Path(__file__).resolve().parents[3] / "vgpn_bt" / "sim" / "data" / "worlds"


def _write(path: Path, pcm: bytes, *, rate: int = 16000, channels: int = 1) -> Path:
    samples = np.frombuffer(pcm, dtype="<i2")
    if rate != 16000:  # a crude upsampling: the CLI must convert it back
        samples = np.repeat(samples, rate // 16000)
    frames = np.repeat(samples[:, None], channels, axis=1)
    with wave.open(str(path), "wb") as out:
        out.setnchannels(channels)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(frames.astype("<i2").tobytes())
    return path


def _run(capsys, *argv: str) -> tuple[int, dict]:
    code = main([*argv, "--json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.timeout(90)
def test_listen_wakes_transcribes_and_parses(tmp_path, capsys, speak):
    phrase = speak("hey robot", FLITE_RMS)
    pcm = silence(1.0) + phrase + silence(0.4)
    pcm += speak("go to that black chair", FLITE_RMS) + silence(1.0)
    wav = _write(tmp_path / "command.wav", pcm, rate=48000, channels=2)

    code, out = _run(capsys, "listen", str(wav))

    assert code == 0
    assert out["woke"] is True
    assert abs(out["wake_s"] - (1.0 + speech_bounds(phrase)[1])) < 0.25
    assert out["transcript"] == "go to that black chair"
    assert out["ok"] is True
    assert out["canonical"] == "goto(chair, black, that)"
    assert out["error"] is None


@pytest.mark.timeout(60)
def test_listen_no_wake_on_the_human_recording(tmp_path, capsys):
    wav = _write(tmp_path / "goforward.wav", GOFORWARD_RAW.read_bytes())

    code, out = _run(capsys, "listen", str(wav), "--no-wake")

    assert code == 0
    assert out["woke"] is None  # no wake word was looked for
    assert out["wake_s"] is None
    assert out["transcript"] == "go forward ten meters"
    assert out["canonical"] == "move(forward, 10, meter)"


@pytest.mark.timeout(60)
def test_listen_without_the_wake_phrase_fails(tmp_path, capsys, speak):
    wav = _write(tmp_path / "nowake.wav", silence(0.5) + speak("stop") + silence(1.0))

    code, out = _run(capsys, "listen", str(wav))

    assert code == 1
    assert out["woke"] is False and out["ok"] is False
    assert "no wake" in out["error"]


def test_listen_on_a_bad_file_is_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"not audio")

    code, out = _run(capsys, "listen", str(bad))

    assert code == 2
    assert "bad.wav" in out["error"]


def _riff(body: bytes) -> bytes:
    return b"RIFF" + struct.pack("<I", len(body) + 4) + b"WAVE" + body


@pytest.mark.parametrize(("riff", "problem"), [
    # the fmt chunk says 16 bytes; the file ends 8 bytes into them
    (_riff(b"fmt " + struct.pack("<IHHI", 16, 1, 1, 16000)),
     "fmt chunk at byte offset 12 is cut off"),
    (_riff(b"fmt " + struct.pack("<IHHIIHH", 16, 1, 1, 16000, 0, 0, 0)
           + b"data" + struct.pack("<I", 4) + bytes(4)),
     "fmt chunk at byte offset 12: bits per sample (byte offset 34) is 0"),
], ids=["cut_fmt", "zero_bits"])
def test_listen_on_a_broken_header_names_the_file_and_offset(tmp_path, capsys, riff, problem):
    bad = tmp_path / "broken.wav"
    bad.write_bytes(riff)

    code, out = _run(capsys, "listen", str(bad))

    assert code == 2
    assert out["error"].startswith(f"{bad}: {problem}"), out["error"]


def test_listen_names_a_world_category_it_cannot_hear(tmp_path, capsys):
    for name in ("scene1_map.yaml", "scene1_map.pgm"):
        shutil.copy(WORLDS / name, tmp_path / name)
    world = tmp_path / "world.yaml"
    world.write_text((WORLDS / "scene1.yaml").read_text().replace("category: shelf",
                                                                  "category: zxqvbook"))
    wav = _write(tmp_path / "quiet.wav", silence(0.5))

    code, out = _run(capsys, "listen", str(wav), "--world", str(world))

    assert code == 2
    assert out["error"].startswith(f"{world}: objects[4] (id 'shelf_1'): field 'category': ")


def test_listen_names_a_world_attribute_that_is_not_words(tmp_path, capsys):
    for name in ("scene1_map.yaml", "scene1_map.pgm"):
        shutil.copy(WORLDS / name, tmp_path / name)
    world = tmp_path / "world.yaml"
    world.write_text((WORLDS / "scene1.yaml").read_text().replace("attributes: [blue]",
                                                                  "attributes: [blue2]"))
    wav = _write(tmp_path / "quiet.wav", silence(0.5))

    code, out = _run(capsys, "listen", str(wav), "--world", str(world))

    assert code == 2
    assert out["error"].startswith(f"{world}: objects[3] "), out["error"]
    assert out["error"].endswith(
        "field 'attributes': attribute 'blue2' is not speakable: use letters only"), out["error"]


def test_say_writes_the_wav(tmp_path, capsys):
    target = tmp_path / "out" / "prompt.wav"

    code, out = _run(capsys, "say", "Sorry, I can't see you!", "--wav", str(target))

    assert code == 0
    assert out["text"] == "Sorry, I can't see you!"
    assert out["wav"] == str(target) and target.stat().st_size > 10000
    assert isinstance(out["played"], bool)


def test_say_nothing_is_bad_input(capsys):
    code, out = _run(capsys, "say", " ")

    assert code == 2
    assert "empty" in out["error"]
