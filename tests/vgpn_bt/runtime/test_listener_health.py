"""The speech listener in the health table: when its thread ends, the device turns unhealthy
(after the debounce), so that the tree faults and says why instead of going silently deaf."""

import pytest

from vgpn_bt.runtime.health import listener_alive
from vgpn_bt.runtime.speech_input import QueuedAudio
from vgpn_bt.speech.listener import Listener
from vgpn_bt.speech.recognizer import SpeechRecognizer


@pytest.mark.timeout(60)
def test_a_dead_listener_is_unhealthy_after_the_grace_period():
    now = [0.0]
    audio = QueuedAudio()
    listener = Listener(audio, SpeechRecognizer())
    healthy = listener_alive(listener, clock=lambda: now[0])
    listener.start()
    try:
        assert healthy()
        audio.close()  # the microphone's stream ends: the listening thread returns
        listener.stop()
        assert not listener.running
        assert healthy()  # within the debounce
        now[0] += 1.0
        assert not healthy()
    finally:
        audio.close()
        listener.stop()
