"""Wake word and command recognition with pocketsphinx (reference/speech-nlu.md §1-§2).

One pocketsphinx decoder holds two searches over a restricted dictionary: a keyphrase search for
the wake phrase and a JSGF search for the command grammar generated from the world's vocabulary.
An :class:`pocketsphinx.Endpointer` cuts the stream into speech segments, so silence costs
nothing and a command ends when the speaker stops. The stream is filtered first by a
:class:`~vgpn_bt.speech.denoise.NoiseSuppressor`: it wakes the robot in steady noise (flite rms
at 20 dB SNR: 24/30 wake phrases heard instead of 3/30) and leaves clean speech as it is.

A JSGF search forces any speech into some sentence of the grammar ("what time is it" can come out
as "walk to the red bed"). Two checks keep such speech from becoming a command:

1. the hypothesis must be a *complete* sentence of the grammar (pocketsphinx returns a partial
   path when the end state is not reached);
2. a second pass with the general English language model decodes the same audio. When speech is
   out of the grammar, the general model finds words that fit the sound much better than the
   grammar's forced sentence: its acoustic log-likelihood per frame is higher by more than
   ``reject_margin``. When both passes heard the same words the sentence is accepted whatever
   the margin; when the general model heard no words at all, it is rejected. Some non-commands
   that share the command words ("open the window" -> "go to the window") stay below the margin
   and get through: ``benchmarks/speech_bench.py`` reports the rate (88-96 % rejected on
   clean voices, 75-92 % at 20 dB SNR).

Both passes score their best path straight from the Viterbi search (``bestpath`` off): building
and searching a word lattice at the end of speech cost 50-470 ms per command (the grammar's
lattice grows fast in noise), the Viterbi backtrace costs nothing, and it heard more commands
right in noise. Its acoustic scores are the lattice's divided by 2**10 (pocketsphinx keeps
senone scores shifted right by ``SENSCR_SHIFT``), which :func:`_acoustic_per_frame` undoes.
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import time
from collections import deque
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.speech.audio import SAMPLE_BYTES, SAMPLE_RATE
from vgpn_bt.speech.denoise import NoiseSuppressor, denoised
from vgpn_bt.speech.dictionary import dictionary_text, restricted_dictionary
from vgpn_bt.speech.grammar import PRONUNCIATIONS, CommandGrammar

logger = logging.getLogger(__name__)

DEFAULT_WAKE_PHRASE = "hey robot"
#: "hey robot" keyphrase threshold. ``speech_bench.py --wake-sweep --quick`` (four voices, 6.3
#: min of prose, clean and at 20 dB, noise suppression on): 1e-35 wakes as often as 1e-40 on
#: clean speech with one clean false wake instead of two, but less often in noise (32/40 vs
#: 35/40). A false wake only makes the robot listen (it moves only on an understood command); a
#: missed wake makes it deaf, so the default keeps 1e-40. Tune per room and microphone.
DEFAULT_WAKE_THRESHOLD = 1e-40
#: Chosen on the benchmark's eight voice sets (four voices, clean and at 20 dB SNR), scoring
#: commands heard right plus non-commands rejected: -0.1 scores 395, 0.0 394, 0.1 393, 0.2 388,
#: 0.3 380. 0.1 keeps every command that higher margins keep; lower ones reject right commands.
DEFAULT_REJECT_MARGIN = 0.1
NOT_UNDERSTOOD = "not understood"
NO_SPEECH = "no speech"

_FRAME_S = 0.01  # pocketsphinx feature frame
#: pocketsphinx stores senone scores shifted right by SENSCR_SHIFT bits; a Viterbi segment's
#: acoustic score is in those units.
_SENSCR_SCALE = 2**10
_WAKE_SEARCH = "wake"
_COMMAND_SEARCH = "command"


@dataclass(frozen=True)
class WakeEvent:
    """The wake phrase was heard.

    Args:
        phrase: the wake phrase.
        start_s: when the phrase started, in seconds from the start of the stream.
        end_s: when it ended.
        detected_s: stream time when the detection fired (end_s plus the decoder's delay).
    """

    phrase: str
    start_s: float
    end_s: float
    detected_s: float


@dataclass(frozen=True)
class Transcript:
    """The outcome of listening for one command.

    Args:
        text: what the grammar heard (words, numbers spelled out); "" when nothing.
        ok: True only for a complete, accepted sentence of the command grammar.
        error: None when ok; otherwise starts with "not understood", "no speech" or "timeout".
        stt_ms: compute time from the end of speech being detected to this result.
        lm_text: what the general language model heard (None without the second pass).
        margin: the second pass's acoustic advantage per frame (natural log); None without it.
        start_s: speech start in stream seconds (None when there was none).
        end_s: speech end in stream seconds.
        endpoint_delay_s: stream time between the speech ending and the endpointer noticing.
        timed_out: no speech began within the timeout.
        stt_cpu_ms: the CPU time of ``stt_ms`` (what it would be on an idle machine).
    """

    text: str
    ok: bool
    error: str | None
    stt_ms: float
    lm_text: str | None = None
    margin: float | None = None
    start_s: float | None = None
    end_s: float | None = None
    endpoint_delay_s: float | None = None
    timed_out: bool = False
    stt_cpu_ms: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict of every field."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


class _SpeechStream:
    """Chunks of any size -> endpointer frames, with the stream clock and a replay buffer.

    Each speech segment starts ``preroll_s`` before the endpointer's speech start: in noise the
    endpointer notices a word only after its quiet onset ("s" of "stop"), which the decoder
    needs.
    """

    def __init__(
        self,
        chunks: Iterable[bytes],
        endpointer: Any,
        *,
        window_s: float,
        preroll_s: float,
        suppressor: NoiseSuppressor | None = None,
    ) -> None:
        # The suppressor's output is sample-aligned with its input: stream times are unchanged.
        self._chunks = iter(chunks if suppressor is None else denoised(chunks, suppressor))
        self.endpointer = endpointer
        self.frame_bytes = endpointer.frame_bytes
        self.preroll_s = preroll_s
        # The endpointer's output lags its input by its window: keep that plus the pre-roll.
        history = int(round((window_s + preroll_s) / endpointer.frame_length)) + 2
        self._recent: deque[tuple[float, bytes]] = deque(maxlen=history)
        self._buffer = b""
        self.samples_in = 0  # samples given to the endpointer so far
        self.exhausted = False
        self.segment_frames = 0  # speech frames emitted since the current segment started
        self.replay = b""  # speech audio after the wake phrase, owed to the command search

    @property
    def now_s(self) -> float:
        return self.samples_in / SAMPLE_RATE

    def frames(self) -> Iterator[tuple[bytes | None, float, bool]]:
        """Yield (speech frame or None, its stream time, segment ended) for every input frame."""
        while not self.exhausted:
            while len(self._buffer) < self.frame_bytes:
                chunk = next(self._chunks, None)
                if chunk is None:
                    yield from self._finish()
                    return
                self._buffer += chunk
            frame, self._buffer = self._buffer[: self.frame_bytes], self._buffer[self.frame_bytes :]
            self._recent.append((self.now_s, frame))
            was_in_speech = self.endpointer.in_speech
            speech = self.endpointer.process(frame)
            self.samples_in += self.frame_bytes // SAMPLE_BYTES
            yield self._emit(speech, was_in_speech)

    def _emit(self, speech: bytes | None, was_in_speech: bool) -> tuple[bytes | None, float, bool]:
        if speech is None:
            return None, self.now_s, False
        start = self.endpointer.speech_start
        if not was_in_speech:
            self.segment_frames = 0
            before = [
                f for t, f in self._recent if start - self.preroll_s - 1e-6 <= t < start - 1e-6
            ]
            self.segment_frames += 1
            stamp = start - len(before) * self.endpointer.frame_length
            return b"".join(before) + speech, stamp, not self.endpointer.in_speech
        stamp = start + self.segment_frames * self.endpointer.frame_length
        self.segment_frames += 1
        return speech, stamp, not self.endpointer.in_speech

    def _finish(self) -> Iterator[tuple[bytes | None, float, bool]]:
        self.exhausted = True
        tail = self._buffer.ljust(self.frame_bytes, b"\0")
        self._buffer = b""
        was_in_speech = self.endpointer.in_speech
        speech = self.endpointer.end_stream(tail)
        self.samples_in += self.frame_bytes // SAMPLE_BYTES
        if speech is not None:
            speech, stamp, _ = self._emit(speech, was_in_speech)
            yield speech, stamp, True
        elif was_in_speech:
            yield b"", self.now_s, True


class SpeechRecognizer:
    """Wake word, then one command, from a 16 kHz mono int16 stream.

    Args:
        vocabulary: the world's categories and attributes (the household default when None).
        wake_phrase: the keyphrase that wakes the robot.
        wake_threshold: keyphrase detection threshold; lower fires more readily (and falsely).
        extra_pronunciations: word -> "PH ON ES" for words not in the CMU dictionary, or to
            replace its pronunciations and the grammar's (``grammar.PRONUNCIATIONS``).
        second_pass: decode with the general language model to reject out-of-grammar speech.
        reject_margin: reject when the general model's acoustic fit per frame beats the
            grammar's by more than this (natural log units).
        endpointer_window: seconds of audio the endpointer judges at once.
        endpointer_ratio: fraction of that window that must be speech (or silence) to switch.
        speech_timeout_s: after waking, give up when no speech starts within this many seconds.
        max_command_s: cut a command that runs longer than this.
        preroll_s: audio from before the endpointer's speech start given to the decoders.
        min_speech_s: speech segments shorter than this are ignored (clicks, the tail of the
            wake phrase).
        noise_suppression: filter steady background noise out of the stream before the
            endpointer and the decoders hear it.

    Raises:
        MissingPronunciation: a grammar or wake word with no pronunciation (named).
        GrammarError: a vocabulary term that cannot be spoken.
    """

    def __init__(
        self,
        *,
        vocabulary: Vocabulary | None = None,
        wake_phrase: str = DEFAULT_WAKE_PHRASE,
        wake_threshold: float = DEFAULT_WAKE_THRESHOLD,
        extra_pronunciations: Mapping[str, str] | None = None,
        second_pass: bool = True,
        reject_margin: float = DEFAULT_REJECT_MARGIN,
        endpointer_window: float = 0.3,
        endpointer_ratio: float = 0.9,
        speech_timeout_s: float = 5.0,
        max_command_s: float = 10.0,
        preroll_s: float = 0.3,
        min_speech_s: float = 0.15,
        noise_suppression: bool = True,
    ) -> None:
        import pocketsphinx

        self._ps = pocketsphinx
        self.grammar = CommandGrammar.for_vocabulary(vocabulary)
        self.wake_phrase = " ".join(wake_phrase.lower().split())
        self.wake_threshold = wake_threshold
        self.reject_margin = reject_margin
        self.endpointer_window = endpointer_window
        self.endpointer_ratio = endpointer_ratio
        self.speech_timeout_s = speech_timeout_s
        self.max_command_s = max_command_s
        self.preroll_s = preroll_s
        self.min_speech_s = min_speech_s
        self.noise_suppression = noise_suppression
        words = set(self.grammar.vocabulary_words) | set(self.wake_phrase.split())
        self.pronunciations = restricted_dictionary(
            words, extra_pronunciations={**PRONUNCIATIONS, **(extra_pronunciations or {})}
        )
        self._decoder = self._restricted_decoder()
        self._decoder.add_keyphrase(_WAKE_SEARCH, self.wake_phrase)
        self._decoder.add_jsgf_string(_COMMAND_SEARCH, self.grammar.jsgf())
        self._general = _general_decoder(pocketsphinx) if second_pass else None
        self._stream: _SpeechStream | None = None
        self._stream_key: object = None
        # Live cepstral mean normalisation carries over between utterances; reset() restores
        # the start values, so a result never depends on what was heard before the reset.
        self._initial_cmn = [(d, d.get_cmn()) for d in (self._decoder, self._general) if d]

    def _restricted_decoder(self) -> Any:
        handle, path = tempfile.mkstemp(prefix="vgpn-", suffix=".dict")
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as file:
                file.write(dictionary_text(self.pronunciations))
            return self._ps.Decoder(
                lm=None,
                dict=path,
                kws_threshold=self.wake_threshold,
                bestpath=False,
                loglevel="FATAL",
            )
        finally:
            os.unlink(path)

    # ---- streams ----

    def reset(self, *, normalisation: bool = True) -> None:
        """Forget the current stream (endpointer state and replay audio).

        Args:
            normalisation: also restore the start values of the cepstral mean normalisation,
                which otherwise keeps adapting to the room and microphone. Restoring makes a
                result independent of what was heard before; keeping it is what a robot
                listening all day does (and is more accurate in steady noise).
        """
        self._stream = None
        self._stream_key = None
        if normalisation:
            for decoder, cmn in self._initial_cmn:
                decoder.set_cmn(cmn)

    def _stream_for(self, chunks: Iterable[bytes]) -> _SpeechStream:
        # The same iterable passed again continues the same stream (wake, then command).
        if self._stream is None or self._stream_key is not chunks or self._stream.exhausted:
            endpointer = self._ps.Endpointer(
                window=self.endpointer_window,
                ratio=self.endpointer_ratio,
                sample_rate=SAMPLE_RATE,
            )
            self._stream = _SpeechStream(
                chunks,
                endpointer,
                window_s=self.endpointer_window,
                preroll_s=self.preroll_s,
                suppressor=NoiseSuppressor() if self.noise_suppression else None,
            )
            self._stream_key = chunks
        return self._stream

    # ---- wake word ----

    def wait_for_wake(self, chunks: Iterable[bytes]) -> WakeEvent | None:
        """Consume audio until the wake phrase is heard.

        Pass the same iterable (a source or one iterator) to :meth:`recognize_command` next: it
        continues the stream, starting with whatever was said right after the wake phrase.

        Args:
            chunks: 16 kHz mono int16 chunks (an :class:`~vgpn_bt.speech.audio.AudioSource`).

        Returns:
            The wake event, or None when the audio ended without the phrase.
        """
        stream = self._stream_for(chunks)
        stream.replay = b""
        decoder = self._decoder
        decoder.activate_search(_WAKE_SEARCH)
        segment: list[bytes] = []
        segment_start = 0.0
        for speech, stamp, ended in stream.frames():
            if speech:
                if not segment:
                    segment_start = stamp
                    decoder.start_utt()
                segment.append(speech)
                decoder.process_raw(speech, full_utt=False)
                if decoder.hyp() is not None:
                    decoder.end_utt()
                    return self._woke(stream, segment, segment_start, ended)
            if ended and segment:
                decoder.end_utt()
                segment = []
        return None

    def _woke(
        self, stream: _SpeechStream, segment: list[bytes], segment_start: float, ended: bool
    ) -> WakeEvent:
        words = [s for s in self._decoder.seg() or () if not s.word.startswith("<")]
        audio = b"".join(segment)
        fed_frames = len(audio) // (SAMPLE_BYTES * int(_FRAME_S * SAMPLE_RATE))
        # Without a segmentation (it can be empty after end_utt), the phrase ends where the
        # audio fed so far ends: nothing after it is replayed.
        start_frame = words[0].start_frame if words else 0
        end_frame = words[-1].end_frame + 1 if words else fed_frames
        if not ended:
            stream.replay = audio[int(end_frame * _FRAME_S * SAMPLE_RATE) * SAMPLE_BYTES :]
        event = WakeEvent(
            phrase=self.wake_phrase,
            start_s=round(segment_start + start_frame * _FRAME_S, 3),
            end_s=round(segment_start + end_frame * _FRAME_S, 3),
            detected_s=round(stream.now_s, 3),
        )
        logger.debug("woke: %s", event)
        return event

    # ---- command ----

    def recognize_command(
        self, chunks: Iterable[bytes], *, timeout_s: float | None = None
    ) -> Transcript:
        """Listen for one command: the next speech segment, decoded with the command grammar.

        Args:
            chunks: the stream (the same iterable as given to :meth:`wait_for_wake`).
            timeout_s: give up when no speech starts within this many seconds of stream time
                (default: ``speech_timeout_s``).

        Returns:
            The transcript; ``ok`` False with an ``error`` when nothing usable was said.
        """
        stream = self._stream_for(chunks)
        timeout_s = self.speech_timeout_s if timeout_s is None else timeout_s
        deadline = stream.now_s + timeout_s
        replay, stream.replay = stream.replay, b""
        decoders = self._command_decoders()
        started_at: float | None = None
        if replay:
            # The wake phrase's speech segment goes on: the command may follow without a pause.
            started_at = stream.now_s - len(replay) / (SAMPLE_BYTES * SAMPLE_RATE)
            self._start(decoders, replay)
        from_replay = bool(replay)
        for speech, stamp, ended in stream.frames():
            if started_at is None:
                if not speech:
                    if stream.now_s >= deadline:
                        return _timeout(timeout_s)
                    continue
                started_at = stamp
                from_replay = False
                self._start(decoders, b"")
            if speech:
                for decoder in decoders:
                    decoder.process_raw(speech, full_utt=False)
            too_long = stamp - started_at >= self.max_command_s
            if ended or too_long:
                result = self._finish(decoders, stream, started_at, too_long=too_long)
                if (from_replay and not result.text) or _too_short(result, self.min_speech_s):
                    # The pause after the wake phrase, or a click: wait for the command itself.
                    started_at = None
                    continue
                return result
        if started_at is not None:
            return self._finish(decoders, stream, started_at, too_long=False)
        return Transcript(text="", ok=False, error=f"{NO_SPEECH}: the audio ended", stt_ms=0.0)

    def _command_decoders(self) -> list[Any]:
        self._decoder.activate_search(_COMMAND_SEARCH)
        if self._general is None:
            return [self._decoder]
        # Both passes must see the same features for their scores to be comparable; the
        # restricted decoder's normalisation has also adapted on the wake phrase.
        self._general.set_cmn(self._decoder.get_cmn())
        return [self._decoder, self._general]

    @staticmethod
    def _start(decoders: list[Any], audio: bytes) -> None:
        for decoder in decoders:
            decoder.start_utt()
            if audio:
                decoder.process_raw(audio, full_utt=False)

    def _finish(
        self, decoders: list[Any], stream: _SpeechStream, started_at: float, *, too_long: bool
    ) -> Transcript:
        began = time.perf_counter()
        began_cpu = time.thread_time()
        for decoder in decoders:
            decoder.end_utt()
        text = _hyp_text(self._decoder)
        lm_text = _hyp_text(self._general) if self._general is not None else None
        margin = None
        if self._general is not None and text:
            margin = _acoustic_per_frame(self._general) - _acoustic_per_frame(self._decoder)
            margin = margin if math.isfinite(margin) else None
        speech_end = stream.endpointer.speech_end if not too_long else stream.now_s
        error = self._judge(text, lm_text, margin)
        if too_long and error is None:
            error = f"{NOT_UNDERSTOOD}: speech longer than {self.max_command_s:g} s"
        return Transcript(
            text=text,
            ok=error is None,
            error=error,
            stt_ms=round((time.perf_counter() - began) * 1000.0, 2),
            stt_cpu_ms=round((time.thread_time() - began_cpu) * 1000.0, 2),
            lm_text=lm_text,
            margin=None if margin is None else round(margin, 3),
            start_s=round(started_at, 3),
            end_s=round(speech_end, 3),
            endpoint_delay_s=round(max(0.0, stream.now_s - speech_end), 3),
        )

    def _judge(self, text: str, lm_text: str | None, margin: float | None) -> str | None:
        heard = f" (heard {lm_text!r})" if lm_text else ""
        if not text:
            return f"{NOT_UNDERSTOOD}: no command in the grammar fits{heard}"
        if self._general is not None and not lm_text:
            return f"{NOT_UNDERSTOOD}: {text!r} came from no recognisable words"
        if not self.grammar.matches(text):
            return f"{NOT_UNDERSTOOD}: {text!r} is an incomplete command{heard}"
        if margin is not None and margin > self.reject_margin and lm_text != text:
            return f"{NOT_UNDERSTOOD}: that was not a command{heard}"
        return None

    def transcribe(
        self, chunks: Iterable[bytes], *, wake: bool = True, fresh: bool = True
    ) -> Transcript:
        """Convenience: (optionally) wait for the wake word, then recognise one command.

        Args:
            chunks: the audio.
            wake: wait for the wake phrase first.
            fresh: start from the initial channel normalisation (see :meth:`reset`).

        Returns:
            The transcript; ``error`` starts with "no wake" when the phrase was never heard.
        """
        self.reset(normalisation=fresh)
        if wake and self.wait_for_wake(chunks) is None:
            return Transcript(
                text="", ok=False, error=f"no wake: {self.wake_phrase!r} not heard", stt_ms=0.0
            )
        try:
            return self.recognize_command(chunks)
        finally:
            self.reset(normalisation=False)


def _too_short(transcript: Transcript, min_speech_s: float) -> bool:
    if transcript.start_s is None or transcript.end_s is None:
        return False
    return transcript.end_s - transcript.start_s < min_speech_s


def _timeout(timeout_s: float) -> Transcript:
    return Transcript(
        text="",
        ok=False,
        error=f"timeout: no speech within {timeout_s:g} s",
        stt_ms=0.0,
        timed_out=True,
    )


def _hyp_text(decoder: Any) -> str:
    hyp = decoder.hyp()
    return " ".join(hyp.hypstr.split()) if hyp is not None else ""


def _acoustic_per_frame(decoder: Any) -> float:
    """Mean acoustic log-likelihood per frame over the Viterbi best path's segments.

    The scores are relative to the best senone the decoder scored in each frame; two decoders
    over the same features (the same acoustic model and normalisation) are compared this way,
    and ``benchmarks/speech_bench.py`` measures how well that separates non-commands.
    """
    total = 0.0
    frames = 0
    for segment in decoder.seg() or ():
        if segment.word == "(NULL)":  # a null transition of the grammar: no frames
            continue
        total += math.log(max(segment.ascore, 1e-300)) * _SENSCR_SCALE
        frames += segment.end_frame - segment.start_frame + 1
    return total / frames if frames else -math.inf


def _general_decoder(pocketsphinx: Any) -> Any:
    # The default en-us language model and full dictionary, without the flat-lexicon rescoring
    # pass and the lattice search (see the module docstring): both run after the end of speech.
    # At most 10 word exits and 5000 active HMMs per frame: the same commands heard and
    # non-commands rejected on the benchmark sets as without caps, at half the end-of-speech
    # cost (its backpointer table is what end_utt walks) and about 0.8x the decoding time.
    return pocketsphinx.Decoder(
        fwdflat=False, bestpath=False, maxwpf=10, maxhmmpf=5000, loglevel="FATAL"
    )
