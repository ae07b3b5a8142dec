"""Speech: audio sources, wake word and command recognition (pocketsphinx), TTS (espeak-ng).

Modules: :mod:`~vgpn_bt.speech.audio` (sources), :mod:`~vgpn_bt.speech.grammar` (the command
language as JSGF), :mod:`~vgpn_bt.speech.dictionary` (restricted pronunciations),
:mod:`~vgpn_bt.speech.recognizer` (wake word + command), :mod:`~vgpn_bt.speech.listener` (the
background service), :mod:`~vgpn_bt.speech.tts` (the robot's voice),
:mod:`~vgpn_bt.speech.prompts` (what it says).
"""
