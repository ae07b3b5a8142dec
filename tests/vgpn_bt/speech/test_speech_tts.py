"""TTS through the real espeak-ng, the prompt catalogue, and the spoken prompt heard back."""

from __future__ import annotations

import logging
from concurrent.futures import Future

import pytest

from vgpn_bt.speech.audio import PcmSource, WavFileSource, output_devices, read_wav
from vgpn_bt.speech.prompts import (
    REQUIRED_KEYS,
    MissingPromptField,
    PromptCatalogue,
    PromptError,
    UnknownPrompt,
)
from vgpn_bt.speech.synthetic import silence
from vgpn_bt.speech.tts import Speaker, TtsError

NO_OUTPUT = not output_devices()


def test_catalogue_has_the_agreed_prompts():
    catalogue = PromptCatalogue.load()

    assert set(REQUIRED_KEYS) <= set(catalogue.keys())
    assert catalogue.text("cant_see_you") == "Sorry, I can't see you!"
    assert catalogue.text("where_pointing") == "Sorry, where are you pointing at?"
    assert (
        catalogue.text("no_such_object", object="giraffe") == "Sorry, I can't find a giraffe here."
    )


def test_catalogue_errors_name_the_key(tmp_path):
    catalogue = PromptCatalogue.load()
    with pytest.raises(UnknownPrompt, match="'nope'.*known: ambiguous"):
        catalogue.text("nope")
    with pytest.raises(MissingPromptField, match="'object'"):
        catalogue.text("no_such_object")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("- a\n- b\n", "mapping"),
        ("cant_see_you: [1, 2]\n", "'cant_see_you' must be a non-empty text"),
        ("cant_see_you: 'x {'\n", "bad template"),
        ("cant_see_you: hello\n", "missing prompt keys: where_pointing"),
        ("a: [\n", "not valid YAML"),
    ],
)
def test_bad_catalogue_files_name_the_file(tmp_path, content, message):
    path = tmp_path / "prompts.yaml"
    path.write_text(content)

    with pytest.raises(PromptError, match=message) as caught:
        PromptCatalogue.load(path)
    assert str(path) in str(caught.value)


def test_synthesis_writes_a_wav_and_caches_it(tmp_path):
    speaker = Speaker(cache_dir=tmp_path)

    first = speaker.synthesize("Sorry, I can't see you!")
    stamp = first.stat().st_mtime_ns
    again = speaker.synthesize("Sorry,  I can't see you!")

    samples, rate = read_wav(first)
    assert rate == 22050 and samples.shape[0] / rate > 0.8
    assert again == first and first.stat().st_mtime_ns == stamp
    assert speaker.synthesize("Stopping.") != first
    assert len(list(tmp_path.glob("*.wav"))) == 2


def test_prefetch_synthesises_every_fixed_prompt(tmp_path):
    speaker = Speaker(cache_dir=tmp_path)
    speaker.prefetch()

    fixed = [t for t in speaker.catalogue.prompts.values() if "{" not in t]
    assert len(list(tmp_path.glob("*.wav"))) == len(fixed)


@pytest.mark.skipif(not NO_OUTPUT, reason="this machine has a sound output device")
def test_without_a_sound_device_the_prompt_is_logged_not_played(tmp_path, caplog):
    speaker = Speaker(cache_dir=tmp_path)

    with caplog.at_level(logging.INFO, logger="vgpn_bt.speech.tts"):
        spoken = speaker.say_prompt("no_such_object", object="chair")

    assert spoken.played is False
    assert spoken.text == "Sorry, I can't find a chair here."
    assert spoken.wav.exists() and spoken.duration_s > 1.0
    assert "not played" in caplog.text and "chair" in caplog.text


def test_non_blocking_say_returns_a_future_and_keeps_order(tmp_path):
    with Speaker(cache_dir=tmp_path, play=False) as speaker:
        futures = [speaker.say(text, block=False) for text in ("One.", "Two.", "Three.")]
        assert all(isinstance(f, Future) for f in futures)
        results = [f.result(timeout=30) for f in futures]

    assert [r.text for r in results] == ["One.", "Two.", "Three."]
    assert [s.text for s in speaker.history] == ["One.", "Two.", "Three."]


def test_empty_text_and_a_bad_voice_are_errors(tmp_path):
    with pytest.raises(TtsError, match="empty"):
        Speaker(cache_dir=tmp_path, play=False).synthesize("  ")
    with pytest.raises(TtsError, match="no voice 'no-such-voice-xx'"):
        Speaker(cache_dir=tmp_path, voice="no-such-voice-xx")
    with pytest.raises(TtsError, match="no voice 'en-us\\+nobody'"):
        Speaker(cache_dir=tmp_path, voice="en-us+nobody")


def test_the_listener_is_paused_while_speaking(tmp_path):
    calls = []

    class Recorder:
        def pause(self) -> None:
            calls.append("pause")

        def resume(self) -> None:
            calls.append("resume")

    Speaker(cache_dir=tmp_path, listener=Recorder(), play=False).say("I have arrived.")

    assert calls == ["pause", "resume"]


def test_what_the_robot_says_is_what_the_recogniser_hears(tmp_path, recognizer):
    # espeak-ng's klatt voice at 140 wpm is the one pocketsphinx follows (reference §1).
    speaker = Speaker(cache_dir=tmp_path, voice="en-us+klatt", rate_wpm=140, play=False)
    spoken = speaker.say("turn around")

    audio = silence(0.5) + WavFileSource(spoken.wav).pcm + silence(0.8)
    transcript = recognizer.transcribe(PcmSource(audio), wake=False)

    assert transcript.text == "turn around" and transcript.ok


class PauseRecorder:
    """A Pausable that writes its calls into a shared list (the order is what is tested)."""

    def __init__(self, calls: list, *, fail_pause: bool = False) -> None:
        self.calls = calls
        self.fail_pause = fail_pause

    def pause(self) -> None:
        self.calls.append("pause")
        if self.fail_pause:
            raise RuntimeError("the microphone is gone")

    def resume(self) -> None:
        self.calls.append("resume")


def test_speaking_listeners_are_told_around_the_whole_deaf_time(tmp_path):
    calls: list = []
    speaker = Speaker(cache_dir=tmp_path, listener=PauseRecorder(calls), play=False)

    def broken(speaking: bool) -> None:
        raise RuntimeError("a broken listener")

    speaker.add_speaking_listener(lambda speaking: calls.append(("speaking", speaking)))
    speaker.add_speaking_listener(broken)  # logged; the robot still speaks
    speaker.add_speaking_listener(lambda speaking: calls.append(("second", speaking)))
    spoken = speaker.say_prompt("busy")

    assert calls == [("speaking", True), ("second", True), "pause", "resume",
                     ("speaking", False), ("second", False)]
    assert spoken.text == speaker.catalogue.text("busy")
    assert spoken.wav.exists() and spoken.duration_s > 1.0


def test_speaking_listeners_hear_the_end_when_speaking_fails(tmp_path):
    calls: list = []
    speaker = Speaker(cache_dir=tmp_path, listener=PauseRecorder(calls, fail_pause=True),
                      play=False)
    speaker.add_speaking_listener(lambda speaking: calls.append(("speaking", speaking)))

    with pytest.raises(RuntimeError, match="microphone"):
        speaker.say("Stopping.")
    assert calls == [("speaking", True), "pause", ("speaking", False)]

    calls.clear()  # a synthesis error comes before anything is said: nobody is told
    with pytest.raises(TtsError, match="empty"):
        speaker.say("   ")
    assert calls == []
