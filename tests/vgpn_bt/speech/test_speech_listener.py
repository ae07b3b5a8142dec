"""The listener service on its own thread, over real synthesised audio."""

from __future__ import annotations

import pytest

from vgpn_bt.speech.audio import PcmSource
from vgpn_bt.speech.listener import Listener
from vgpn_bt.speech.synthetic import FLITE_RMS, FLITE_SLT, silence


def _drain(listener: Listener, timeout: float = 60.0) -> list:
    events = []
    while True:
        event = listener.next_event(timeout=timeout)
        assert event is not None, f"no event within {timeout} s; got {events}"
        events.append(event)
        if event.kind == "stopped":
            return events


@pytest.mark.timeout(90)
def test_woke_transcript_and_timeout_events_in_order(recognizer, speak):
    pcm = (
        silence(1.0) + speak("hey robot", FLITE_SLT) + silence(0.4)
        + speak("turn around", FLITE_SLT)
        + silence(1.5) + speak("hey robot", FLITE_RMS) + silence(0.4)
        + speak("what time is it", FLITE_RMS) + silence(1.5)
        + speak("hey robot", FLITE_SLT) + silence(3.0)
    )  # fmt: skip
    seen = []
    listener = Listener(PcmSource(pcm), recognizer, speech_timeout_s=2.0, on_event=seen.append)

    with listener:
        events = _drain(listener)

    kinds = [e.kind for e in events]
    assert kinds == ["woke", "transcript", "woke", "transcript", "woke", "timeout", "stopped"]
    assert events[1].transcript.text == "turn around" and events[1].transcript.ok
    assert not events[3].transcript.ok
    assert events[3].transcript.error.startswith("not understood")
    assert events[5].transcript.timed_out
    assert events[-1].error is None
    assert [e.kind for e in seen] == kinds
    assert events[0].wake.end_s < events[2].wake.end_s < events[4].wake.end_s
    assert not listener.running


@pytest.mark.timeout(60)
def test_a_paused_listener_hears_nothing(recognizer, speak):
    pcm = silence(1.0) + speak("hey robot") + silence(0.4) + speak("stop") + silence(1.0)
    listener = Listener(PcmSource(pcm), recognizer)
    listener.pause()

    with listener:
        events = _drain(listener)

    assert [e.kind for e in events] == ["stopped"]
    assert listener.paused
    listener.resume()
    assert not listener.paused


@pytest.mark.timeout(60)
def test_without_the_wake_word_every_command_is_an_event(recognizer, speak):
    pcm = silence(0.5) + speak("go there") + silence(1.0) + speak("stop", FLITE_RMS) + silence(1.0)
    listener = Listener(PcmSource(pcm), recognizer, require_wake=False)

    with listener:
        events = _drain(listener)

    assert [e.kind for e in events] == ["transcript", "transcript", "stopped"]
    assert [e.transcript.text for e in events[:2]] == ["go there", "stop"]


@pytest.mark.timeout(30)
def test_a_failing_source_stops_with_the_error(recognizer):
    def broken():
        yield silence(0.1)
        raise OSError("device unplugged")

    listener = Listener(broken(), recognizer)
    with listener:
        events = _drain(listener)

    assert events[-1].kind == "stopped"
    assert "device unplugged" in events[-1].error


def test_a_listener_starts_once(recognizer):
    listener = Listener(PcmSource(silence(0.2)), recognizer)
    listener.start()
    with pytest.raises(RuntimeError, match="already started"):
        listener.start()
    listener.stop()
