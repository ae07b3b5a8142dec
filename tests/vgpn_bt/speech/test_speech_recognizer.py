"""Wake word and command recognition on real audio: synthesised voices and a human recording."""

from __future__ import annotations

from pathlib import Path

import pytest

from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.speech.audio import PcmSource
from vgpn_bt.speech.dictionary import MissingPronunciation
from vgpn_bt.speech.recognizer import SpeechRecognizer
from vgpn_bt.speech.synthetic import (
    ESPEAK_KLATT,
    FLITE_RMS,
    FLITE_SLT,
    silence,
    speech_bounds,
)

GOFORWARD_RAW = Path("/usr/share/pocketsphinx/test/data/goforward.raw")
FLITE_VOICES = pytest.mark.parametrize("voice", [FLITE_SLT, FLITE_RMS], ids=lambda v: v.name)

COMMANDS = (
    "go to that black chair",
    "go there",
    "come here",
    "turn around",
    "move forward two meters",
    "stop",
    "please go to this red table",
    "could you turn right forty five degrees",
)

# Not commands. Several share words with the command language ("table", "door", "robot").
OUT_OF_GRAMMAR = (
    "what time is it",
    "hello how are you",
    "where is the kitchen",
    "good morning robot",
    "tell me a joke",
    "i like my new chair",
)

# About two and a half minutes of everyday speech over three voices, none of it the wake phrase.
# (Speech that mentions "our robot" can wake it at the default threshold: the benchmark counts
# such near misses separately.)
PROSE = (
    "The library opens at nine in the morning and closes late in the evening. Students come "
    "to read, to write their essays and to meet their friends. On rainy days the reading room "
    "is full, and the quiet is broken only by the turning of pages and the soft hum of the "
    "lights. The old building has tall windows that face the river, and in winter the "
    "afternoon sun reaches almost to the far wall.",
    "Our neighbours have a large garden behind the house, with apple trees, a small pond and "
    "a wooden bench where they sit in the summer. Every autumn they invite the whole street "
    "to pick the apples, and the children climb the trees while the parents make juice and "
    "talk about the weather, the school and the price of everything.",
    "To make a good soup you need fresh vegetables, a little salt, some pepper and plenty of "
    "time. Chop the onions first and let them cook slowly in butter until they are soft and "
    "golden. Then add the carrots, the potatoes and the stock, and let everything simmer for "
    "half an hour. Taste it before you serve it, and do not forget the bread.",
    "The train to the city leaves every twenty minutes from the second platform. In the "
    "morning it is crowded with people going to work, reading the news on their phones or "
    "looking out at the fields. The journey takes about forty minutes, and the last stop is "
    "right in the middle of the old town, close to the market and the cathedral.",
)


def _wake_file(speak, command: str, voice, *, gap_s: float = 0.4) -> tuple[bytes, float]:
    """1 s silence + wake phrase + gap + command + 1 s; returns the PCM and the phrase's end."""
    phrase = speak("hey robot", voice)
    _, phrase_end = speech_bounds(phrase)
    pcm = silence(1.0) + phrase + silence(gap_s) + speak(command, voice) + silence(1.0)
    return pcm, 1.0 + phrase_end


@FLITE_VOICES
@pytest.mark.parametrize("command", ["go to that black chair", "turn ninety degrees left"])
def test_wakes_at_the_right_time_then_hears_the_command(recognizer, speak, voice, command):
    pcm, phrase_end = _wake_file(speak, command, voice)
    source = PcmSource(pcm)
    recognizer.reset()

    wake = recognizer.wait_for_wake(source)
    transcript = recognizer.recognize_command(source)

    assert wake is not None
    assert abs(wake.end_s - phrase_end) < 0.25, (wake, phrase_end)
    assert wake.start_s < wake.end_s <= wake.detected_s
    assert transcript.ok, transcript
    assert transcript.text == command
    assert transcript.start_s > wake.end_s


@FLITE_VOICES
def test_commands_are_recognised_word_for_word(recognizer, speak, voice):
    # Recognition is statistical: the benchmark measures ~97 % sentences on flite voices, so
    # one miss in eight is tolerated here; more is a regression.
    heard = {}
    for command in COMMANDS:
        pcm = silence(0.5) + speak(command, voice) + silence(0.8)
        transcript = recognizer.transcribe(PcmSource(pcm), wake=False)
        assert transcript.end_s > transcript.start_s
        heard[command] = transcript.text if transcript.ok else None
    misses = {said: got for said, got in heard.items() if said != got}
    assert len(misses) <= 1, misses


def test_the_human_recording_goforward_raw(recognizer):
    transcript = recognizer.transcribe(PcmSource.from_raw_file(GOFORWARD_RAW), wake=False)

    assert transcript.ok, transcript
    assert transcript.text == "go forward ten meters"


def test_the_human_recording_after_a_synthesised_wake_phrase(recognizer, speak):
    human = PcmSource.from_raw_file(GOFORWARD_RAW).pcm
    pcm = silence(1.0) + speak("hey robot", FLITE_RMS) + silence(0.5) + human + silence(0.5)

    transcript = recognizer.transcribe(PcmSource(pcm), wake=True)

    assert transcript.text == "go forward ten meters"
    assert transcript.ok


def test_a_command_said_in_one_breath_with_the_wake_phrase(recognizer, speak):
    # No pause: the command starts inside the wake phrase's speech segment and is replayed.
    pcm = silence(1.0) + speak("hey robot turn around", FLITE_SLT) + silence(1.0)
    source = PcmSource(pcm)
    recognizer.reset()

    wake = recognizer.wait_for_wake(source)
    transcript = recognizer.recognize_command(source)

    assert wake is not None
    assert transcript.text == "turn around"
    assert transcript.ok


def test_espeak_klatt_voice_wakes_and_is_understood(recognizer, speak):
    pcm, phrase_end = _wake_file(speak, "turn left", ESPEAK_KLATT)
    source = PcmSource(pcm)
    recognizer.reset()

    wake = recognizer.wait_for_wake(source)
    transcript = recognizer.recognize_command(source)

    assert wake is not None and abs(wake.end_s - phrase_end) < 0.3
    assert transcript.text == "turn left" and transcript.ok


@FLITE_VOICES
def test_out_of_grammar_speech_is_not_understood(recognizer, speak, voice):
    accepted = {}
    for sentence in OUT_OF_GRAMMAR:
        pcm = silence(0.5) + speak(sentence, voice) + silence(0.8)
        transcript = recognizer.transcribe(PcmSource(pcm), wake=False)
        if transcript.ok:
            accepted[sentence] = transcript.text
        else:
            assert transcript.error.startswith("not understood"), transcript
    # The rejection is statistical too (the benchmark measures ~85-90 %): one in six may pass.
    assert len(accepted) <= 1, accepted


def test_no_wake_in_minutes_of_speech_without_the_phrase(recognizer, speak):
    voices = (FLITE_SLT, FLITE_RMS, ESPEAK_KLATT)
    pcm = b"".join(
        speak(paragraph, voices[i % len(voices)]) + silence(0.6)
        for i, paragraph in enumerate(PROSE * 2)
    )
    assert len(pcm) / 32000 >= 120.0  # at least two minutes of speech

    source = PcmSource(pcm)
    recognizer.reset()
    assert recognizer.wait_for_wake(source) is None


@FLITE_VOICES
def test_the_wake_phrase_is_heard_after_other_speech_in_one_breath(recognizer, speak, voice):
    pcm = silence(0.5) + speak("okay listen to me now hey robot go to that chair", voice)
    source = PcmSource(pcm + silence(1.0))
    recognizer.reset()

    wake = recognizer.wait_for_wake(source)
    transcript = recognizer.recognize_command(source)

    assert wake is not None and wake.end_s > 1.0, wake  # after "okay listen to me now"
    assert transcript.ok and transcript.text == "go to that chair", transcript


def test_that_is_the_stressed_demonstrative_unless_told_otherwise(recognizer):
    assert recognizer.pronunciations["that"] == ("DH AE T",)
    assert recognizer.pronunciations["the"] == ("DH AH", "DH IY")

    weak = SpeechRecognizer(extra_pronunciations={"that": "DH AH T"}, second_pass=False)
    assert weak.pronunciations["that"] == ("DH AH T",)


def test_timeout_when_nothing_is_said_after_waking(recognizer, speak):
    pcm = silence(1.0) + speak("hey robot") + silence(3.0)
    source = PcmSource(pcm)
    recognizer.reset()

    assert recognizer.wait_for_wake(source) is not None
    transcript = recognizer.recognize_command(source, timeout_s=2.0)

    assert transcript.timed_out
    assert not transcript.ok
    assert transcript.error.startswith("timeout")


def test_silence_only_is_no_speech(recognizer):
    transcript = recognizer.transcribe(PcmSource(silence(2.0)), wake=False)

    assert not transcript.ok
    assert transcript.error.startswith("no speech")


def test_no_wake_phrase_means_no_command(recognizer, speak):
    pcm = silence(0.5) + speak("turn around") + silence(1.0)

    transcript = recognizer.transcribe(PcmSource(pcm), wake=True)

    assert not transcript.ok
    assert transcript.error.startswith("no wake")


def test_the_world_vocabulary_shapes_what_can_be_heard(speak):
    world = Vocabulary.of(categories=["fridge", "trash can"], attributes=["green"])
    recognizer = SpeechRecognizer(vocabulary=world, second_pass=False)
    assert "chair" not in recognizer.grammar.vocabulary_words

    pcm = silence(0.5) + speak("go to the green trash can") + silence(0.8)
    transcript = recognizer.transcribe(PcmSource(pcm), wake=False)

    assert transcript.text == "go to the green trash can"
    assert transcript.ok
    assert transcript.lm_text is None


def test_a_world_word_without_pronunciation_is_named():
    world = Vocabulary.of(categories=["chair", "zorbleflax"])

    with pytest.raises(MissingPronunciation, match="zorbleflax"):
        SpeechRecognizer(vocabulary=world, second_pass=False)


def test_an_extra_pronunciation_makes_a_custom_wake_phrase(speak):
    recognizer = SpeechRecognizer(
        wake_phrase="hey turtlebot",
        extra_pronunciations={"turtlebot": "T ER T AH L B AA T"},
        second_pass=False,
    )
    pcm = silence(1.0) + speak("hey turtlebot") + silence(0.4) + speak("stop") + silence(1.0)

    transcript = recognizer.transcribe(PcmSource(pcm), wake=True)

    assert transcript.text == "stop" and transcript.ok


def test_audio_that_ends_mid_speech_is_handled(recognizer, speak):
    cut = speak("the weather is nice today and the sun is shining")[:-4000]
    recognizer.reset()
    assert recognizer.wait_for_wake(PcmSource(silence(0.3) + cut)) is None

    transcript = recognizer.transcribe(PcmSource(silence(0.3) + cut), wake=False)
    assert not transcript.ok and transcript.error.startswith(("not understood", "no speech"))


def test_a_click_after_the_wake_phrase_is_not_a_command(recognizer, speak):
    click = (b"\xff\x7f\x01\x80" * 400) + silence(0.01)  # 0.1 s full-scale square wave
    pcm = silence(1.0) + speak("hey robot") + silence(1.0) + click + silence(1.0)
    pcm += speak("turn left") + silence(1.0)
    source = PcmSource(pcm)
    recognizer.reset()

    assert recognizer.wait_for_wake(source) is not None
    transcript = recognizer.recognize_command(source)

    assert transcript.text == "turn left" and transcript.ok
