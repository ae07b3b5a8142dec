"""Noise suppression benchmark: the real recogniser, with and without :class:`NoiseSuppressor`.

Run: ``.venv/bin/python benchmarks/denoise_bench.py [--quick] [--json] [--snr 20 10]
[--config none --config default --config over=1,floor=-15 ...]``

Every file is filtered whole by a fresh suppressor (``process`` + ``flush``) before the
recogniser hears it through :class:`~vgpn_bt.speech.audio.PcmSource`; the recogniser's own
suppressor is switched off (``noise_suppression=False``), so each configuration is heard once.
The sentences, noise seeds and scoring are those of ``benchmarks/speech_bench.py``
(flite slt and rms, white noise scaled over the speech-active samples):

* commands: the 30 commands, exact sentences (a rejected command counts as wrong);
* out-of-grammar: its 24 non-commands, how many were rejected;
* wake: silence + "hey robot" + command files, hits (phrase end found within 0.3 s) and the
  end-to-end exact commands;
* false wakes: its prose, in the set's own condition (clean or noisy);
* denoise RTF: CPU time of the suppressor / audio time, one core.

A configuration is ``none`` (no suppressor), ``default`` (the suppressor's defaults) or
``over=OVER_SUBTRACTION,floor=FLOOR_DB`` (and optionally ``dd=DD_SMOOTHING``); what is not given
is the suppressor's default.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from speech_bench import COMMANDS, OUT_OF_GRAMMAR, PROSE, print_misses, speech  # noqa: E402

from vgpn_bt.speech import recognizer  # noqa: E402
from vgpn_bt.speech.audio import SAMPLE_RATE, PcmSource  # noqa: E402
from vgpn_bt.speech.denoise import (  # noqa: E402
    DEFAULT_FLOOR_DB,
    DEFAULT_OVER_SUBTRACTION,
    suppress_noise,
)
from vgpn_bt.speech.recognizer import SpeechRecognizer  # noqa: E402
from vgpn_bt.speech.synthetic import (  # noqa: E402
    FLITE_RMS,
    FLITE_SLT,
    Voice,
    add_white_noise,
    silence,
    speech_bounds,
)

VOICES = (FLITE_SLT, FLITE_RMS)
DEFAULT_CONFIGS = ("none", "default")
DEFAULT_PARAMS = {"over_subtraction": DEFAULT_OVER_SUBTRACTION, "floor_db": DEFAULT_FLOOR_DB}
_PARAMETERS = {"over": "over_subtraction", "floor": "floor_db", "dd": "dd_smoothing"}
_CONFIG_HELP = "over=OVER_SUBTRACTION,floor=FLOOR_DB[,dd=DD_SMOOTHING]"


@dataclass(frozen=True)
class Config:
    """No suppressor (``params`` None) or the suppressor with these parameters."""

    name: str
    params: dict | None

    @classmethod
    def parse(cls, text: str) -> Config:
        if text == "none":
            return cls("none", None)
        params = {}
        for item in text.split(",") if text != "default" else ():
            key, _, value = item.partition("=")
            try:
                params[_PARAMETERS[key]] = float(value)
            except (KeyError, ValueError):
                message = f"--config {text!r}: expected 'none' or {_CONFIG_HELP}"
                raise SystemExit(message) from None
        params = {**DEFAULT_PARAMS, **params}
        name = f"x{params['over_subtraction']:g} {params['floor_db']:g} dB"
        if "dd_smoothing" in params:
            name += f" dd {params['dd_smoothing']:g}"
        return cls(name, params)


@dataclass
class SetResult:
    """Numbers for one voice in one condition under one configuration."""

    config: str
    voice: str
    condition: str
    commands: int = 0
    exact: int = 0
    oog: int = 0
    oog_rejected: int = 0
    wake_files: int = 0
    wake_hits: int = 0
    e2e_exact: int = 0
    prose_s: float = 0.0
    false_wakes: int = 0
    audio_s: float = 0.0
    denoise_cpu_s: float = 0.0
    misses: list[str] = field(default_factory=list)
    oog_accepted: list[str] = field(default_factory=list)

    def row(self) -> dict:
        return {
            "config": self.config,
            "voice": self.voice,
            "condition": self.condition,
            "commands_exact": f"{self.exact}/{self.commands}",
            "oog_rejected": f"{self.oog_rejected}/{self.oog}",
            "wake_hits": f"{self.wake_hits}/{self.wake_files}",
            "wake_command_exact": f"{self.e2e_exact}/{self.wake_files}",
            "false_wakes": self.false_wakes,
            "prose_min": round(self.prose_s / 60.0, 1),
            "denoise_rtf": round(self.denoise_cpu_s / self.audio_s, 4)
            if self.denoise_cpu_s
            else None,
            "misses": self.misses,
            "oog_accepted": self.oog_accepted,
        }


class Bench:
    """One recogniser, synthesised speech cached across configurations."""

    def __init__(self, *, quick: bool) -> None:
        self.quick = quick
        self.recognizer = SpeechRecognizer(noise_suppression=False)

    def _heard(self, pcm: bytes, *, snr_db: float | None, seed: int, config: Config,
               result: SetResult) -> PcmSource:  # fmt: skip
        """The file as the recogniser hears it: noise added, then (maybe) suppressed."""
        if snr_db is not None:
            pcm = add_white_noise(pcm, snr_db=snr_db, seed=seed)
        result.audio_s += len(pcm) / (2 * SAMPLE_RATE)
        if config.params is not None:
            began = time.process_time()
            pcm = suppress_noise(pcm, **config.params)
            result.denoise_cpu_s += time.process_time() - began
        return PcmSource(pcm)

    def run_set(self, voice: Voice, *, snr_db: float | None, config: Config) -> SetResult:
        condition = "clean" if snr_db is None else f"{snr_db:g} dB"
        result = SetResult(config=config.name, voice=voice.name, condition=condition)
        self.recognizer.reset()  # each set starts from the initial normalisation
        commands = COMMANDS[::3] if self.quick else COMMANDS
        sentences = OUT_OF_GRAMMAR[::3] if self.quick else OUT_OF_GRAMMAR
        heard = {"snr_db": snr_db, "config": config, "result": result}
        # The same files and noise seeds as speech_bench.py.
        for index, command in enumerate(commands):
            pcm = silence(0.5) + speech(command, voice) + silence(0.8)
            transcript = self.recognizer.transcribe(
                self._heard(pcm, seed=index, **heard), wake=False, fresh=False
            )
            result.commands += 1
            if transcript.ok and transcript.text == command:
                result.exact += 1
            else:
                result.misses.append(f"{command!r} -> {transcript.text!r} ({transcript.error})")
        for index, sentence in enumerate(sentences):
            pcm = silence(0.5) + speech(sentence, voice) + silence(0.8)
            transcript = self.recognizer.transcribe(
                self._heard(pcm, seed=100 + index, **heard), wake=False, fresh=False
            )
            result.oog += 1
            if transcript.ok:
                result.oog_accepted.append(f"{sentence!r} -> {transcript.text!r}")
            else:
                result.oog_rejected += 1
        phrase = speech("hey robot", voice)
        _, phrase_end = speech_bounds(phrase)
        for index, command in enumerate(commands):
            pcm = silence(1.0) + phrase + silence(0.4) + speech(command, voice) + silence(1.0)
            source = self._heard(pcm, seed=200 + index, **heard)
            self.recognizer.reset(normalisation=False)
            wake = self.recognizer.wait_for_wake(source)
            result.wake_files += 1
            if wake is None:
                continue
            result.wake_hits += abs(wake.end_s - (1.0 + phrase_end)) < 0.3
            transcript = self.recognizer.recognize_command(source)
            result.e2e_exact += transcript.ok and transcript.text == command
        prose = PROSE[:2] if self.quick else PROSE
        pcm = b"".join(speech(text, voice) + silence(0.6) for text in prose)
        source = self._heard(pcm, seed=300, **heard)
        result.prose_s = len(pcm) / (2 * SAMPLE_RATE)
        self.recognizer.reset(normalisation=False)
        while self.recognizer.wait_for_wake(source) is not None:
            result.false_wakes += 1
        return result


def _markdown(rows: list[dict]) -> str:
    lines = [
        "| suppressor | voice | audio | commands exact | out-of-grammar rejected | wake hits | "
        "wake + command exact | false wakes (min of prose) | denoise RTF |",
        "|" + "---|" * 9,
    ]
    for r in rows:
        lines.append(
            f"| {r['config']} | {r['voice']} | {r['condition']} | {r['commands_exact']} | "
            f"{r['oog_rejected']} | {r['wake_hits']} | {r['wake_command_exact']} | "
            f"{r['false_wakes']} ({r['prose_min']}) | {r['denoise_rtf'] or '-'} |"
        )
    return "\n".join(lines)


def main() -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--json", action="store_true", help="print one JSON object")
    options.add_argument("--quick", action="store_true", help="a third of the sentences")
    options.add_argument(
        "--snr", type=float, nargs="+", default=[20.0], help="noisy conditions, dB SNR"
    )
    options.add_argument("--no-clean", action="store_true", help="only the noisy conditions")
    options.add_argument(
        "--config",
        action="append",
        help=f"'none', 'default' or {_CONFIG_HELP} (repeatable; default: none and default)",
    )
    args = options.parse_args()
    configs = [Config.parse(text) for text in (args.config or DEFAULT_CONFIGS)]
    conditions = ([] if args.no_clean else [None]) + list(args.snr)
    bench = Bench(quick=args.quick)
    began = time.perf_counter()
    rows = []
    for config in configs:
        for snr_db in conditions:
            for voice in VOICES:
                rows.append(bench.run_set(voice, snr_db=snr_db, config=config).row())
                print(_markdown(rows[-1:]).splitlines()[-1], file=sys.stderr, flush=True)
    report = {
        "rows": rows,
        "quick": args.quick,
        "seconds": round(time.perf_counter() - began),
        # The recogniser is still changing: results compare only within one version.
        "recognizer_sha1": hashlib.sha1(Path(recognizer.__file__).read_bytes()).hexdigest(),
    }
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
        return 0
    print(_markdown(rows))
    print_misses(rows, label=lambda r: f"{r['config']} / {r['voice']} / {r['condition']}")
    print(f"\n({report['seconds']} s{', quick' if args.quick else ''}; recognizer.py sha1 "
          f"{report['recognizer_sha1'][:10]})")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
