"""``vgpn listen WAV`` and ``vgpn say TEXT``: the speech path on the command line (DESIGN.md §5)."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from vgpn_bt.cli import BadInput, CommandFailed, CommandResult, add_command
from vgpn_bt.cli.vocabulary_options import add_vocabulary_options, vocabulary_from_args


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``vgpn listen`` and ``vgpn say``."""
    listen = add_command(
        subparsers,
        "listen",
        handler=listen_command,
        help="wake word + speech-to-text + parse on a WAV file",
    )
    listen.add_argument("wav", help="a WAV file (any rate and channel count)")
    listen.add_argument(
        "--no-wake", action="store_true", help="the file holds only the command (no wake phrase)"
    )
    listen.add_argument("--wake-phrase", default="hey robot", help="default: %(default)s")
    listen.add_argument(
        "--threshold", type=float, default=None, help="keyphrase threshold (default 1e-40)"
    )
    add_vocabulary_options(listen)

    say = add_command(subparsers, "say", handler=say_command, help="speak a text with espeak-ng")
    say.add_argument("text", nargs="+", help="what to say")
    say.add_argument("--wav", metavar="OUT", help="also write the synthesised WAV here")
    say.add_argument("--voice", default="en-us", help="espeak-ng voice (default: %(default)s)")


def listen_command(args: argparse.Namespace) -> CommandResult:
    """Recognise the command in ``args.wav`` and parse it; exit 1 when not understood.

    Raises:
        BadInput: the WAV, semantic map or vocabulary cannot be read, or a word of the world
            has no pronunciation.
    """
    from vgpn_bt.speech.audio import AudioFormatError, WavFileSource
    from vgpn_bt.speech.dictionary import BadPronunciation, MissingPronunciation
    from vgpn_bt.speech.grammar import GrammarError
    from vgpn_bt.speech.recognizer import DEFAULT_WAKE_THRESHOLD, SpeechRecognizer

    try:
        source = WavFileSource(args.wav)
    except AudioFormatError as error:
        raise BadInput(str(error)) from error
    vocabulary = vocabulary_from_args(args)
    try:
        recognizer = SpeechRecognizer(
            vocabulary=vocabulary,
            wake_phrase=args.wake_phrase,
            wake_threshold=DEFAULT_WAKE_THRESHOLD if args.threshold is None else args.threshold,
        )
    except (MissingPronunciation, GrammarError) as error:
        raise unsayable_word(error, semantic_map=args.world, wake_phrase=args.wake_phrase,
                             wake_phrase_field="--wake-phrase") from error
    except BadPronunciation as error:
        raise BadInput(str(error)) from error
    recognizer.reset()
    wake = None if args.no_wake else recognizer.wait_for_wake(source)
    payload = {
        "woke": None if args.no_wake else wake is not None,  # null: no wake word was checked
        "transcript": None,
        "ok": False,
        "canonical": None,
        "error": None,
        "wake_s": None if wake is None else wake.end_s,
        "stt": None,
        "parse": None,
    }
    if payload["woke"] is False:
        payload["error"] = f"no wake: {recognizer.wake_phrase!r} not heard in {args.wav}"
        return CommandResult(payload=payload, text=payload["error"], ok=False)
    transcript = recognizer.recognize_command(source)
    payload["transcript"] = transcript.text or None
    payload["stt"] = transcript.to_json()
    if not transcript.ok:
        payload["error"] = transcript.error
        return CommandResult(payload=payload, text=f"heard: {transcript.error}", ok=False)
    from vgpn_bt.language.parser import CommandParser

    parsed = CommandParser(vocabulary=vocabulary).parse(transcript.text)
    payload.update(ok=parsed.ok, canonical=parsed.canonical, error=parsed.error)
    payload["parse"] = parsed.to_json()
    text = f"heard: {transcript.text}\n" + (
        f"  {parsed.canonical}" if parsed.ok else f"  not understood: {parsed.error}"
    )
    return CommandResult(payload=payload, text=text, ok=parsed.ok)


def unsayable_word(
    error: Exception,
    *,
    semantic_map: str | Path | None,
    wake_phrase: str,
    wake_phrase_field: str,
) -> BadInput:
    """The one-line error for a word the recogniser cannot be built to hear (exit 2).

    Names the semantic map's object and field (category or attributes) that holds the word,
    else the wake phrase's origin; the recogniser itself only knows the word.

    Args:
        error: the recogniser's MissingPronunciation or GrammarError.
        semantic_map: the world's semantic map file (None: the household vocabulary).
        wake_phrase: the wake phrase the recogniser was given.
        wake_phrase_field: where that came from, e.g. ``config.yaml: speech.wake_phrase``.
    """
    from vgpn_bt.speech.grammar import GrammarError, phrase_words
    from vgpn_bt.world.semantic_map import SemanticMapError, load_semantic_map

    unsaid = set(getattr(error, "words", ()))  # MissingPronunciation's; a GrammarError has none
    if semantic_map is not None:
        for index, obj in enumerate(load_semantic_map(semantic_map).objects):
            for field, kind, terms in (("category", "category", (obj.category,)),
                                       ("attributes", "attribute", obj.attributes)):
                for term in terms:
                    try:
                        words = unsaid & set(phrase_words(term, kind=kind).split())
                    except GrammarError as unspeakable:
                        problem = str(unspeakable)
                    else:
                        if not words:
                            continue
                        problem = _not_in_dictionary(words, term)
                    return BadInput(str(SemanticMapError(problem, path=semantic_map, index=index,
                                                         object_id=obj.id, field=field)))
    words = unsaid & set(wake_phrase.lower().split())
    if words:
        return BadInput(f"{wake_phrase_field}: {_not_in_dictionary(words, wake_phrase)}")
    return BadInput(str(error))


def _not_in_dictionary(words: set[str], term: str) -> str:
    named = ", ".join(repr(word) for word in sorted(words))
    if words != {term}:
        named += f" (in {term!r})"
    return (f"the recogniser's dictionary has no pronunciation for {named}, so the robot "
            "could not hear it: use another word")


def say_command(args: argparse.Namespace) -> CommandResult:
    """Synthesise (and play, when there is a sound device) ``args.text``.

    Raises:
        CommandFailed: espeak-ng is missing or produced no audio.
        BadInput: the ``--wav`` destination cannot be written.
    """
    from vgpn_bt.speech.tts import Speaker, TtsError

    text = " ".join(args.text).strip()
    if not text:
        raise BadInput("say: nothing to say (the text is empty)")
    try:
        with Speaker(voice=args.voice) as speaker:
            spoken = speaker.say(text)
            wav = None
            if args.wav:
                wav = Path(args.wav)
                try:
                    wav.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(spoken.wav, wav)
                except OSError as error:
                    raise BadInput(f"{wav}: cannot write: {error.strerror}") from error
    except TtsError as error:
        raise CommandFailed(str(error)) from error
    payload = {"text": spoken.text, "wav": None if wav is None else str(wav),
               "played": spoken.played, "duration_s": round(spoken.duration_s, 3)}  # fmt: skip
    shown = "played" if spoken.played else "not played (no sound device)"
    return CommandResult(payload=payload, text=f"{spoken.text!r}: {shown}", ok=True)
