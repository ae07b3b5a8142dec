"""Shared speech fixtures: one recogniser per session, synthesised audio cached per session."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from vgpn_bt.speech.recognizer import SpeechRecognizer
from vgpn_bt.speech.synthetic import FLITE_SLT, Voice, synthesize


@pytest.fixture(scope="session")
def recognizer() -> SpeechRecognizer:
    return SpeechRecognizer()


@pytest.fixture(scope="session")
def speak() -> Callable[[str, Voice], bytes]:
    cache: dict[tuple[str, Voice], bytes] = {}

    def _speak(text: str, voice: Voice = FLITE_SLT) -> bytes:
        if (text, voice) not in cache:
            cache[(text, voice)] = synthesize(text, voice)
        return cache[(text, voice)]

    return _speak
