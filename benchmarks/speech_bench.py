"""Speech benchmark: command accuracy, out-of-grammar rejection, wake word, RTF and latency.

Run: ``.venv/bin/python benchmarks/speech_bench.py [--json] [--quick]``

Audio is synthesised here with the real engines (flite slt and rms, espeak-ng plain and klatt),
each clean and with white noise at 20 dB SNR over the speech-active samples, plus the human
recording ``goforward.raw``. Per voice set:

* commands: word accuracy and exact sentences, counting a rejected command as wrong; and
  instructions right - the transcript parses to the same instruction as what was said (the
  robot does the right thing although a word differs, "move forwards" for "move forward");
* out-of-grammar: sentences that are not commands, and how many were rejected;
* wake: silence + "hey robot" + command files; hits (phrase end found within 0.3 s), and the
  end-to-end exact commands;
* false wakes: continuous prose without the phrase, per hour of speech; "robot" prose (speech
  that mentions the robot without the phrase) is counted separately;
* RTF: decode wall time / audio time (both passes); latency: end of speech -> transcript, i.e.
  the endpointer's delay (stream time) plus the compute after it (wall time). This equals the
  live latency as long as the decoders keep up with real time (RTF < 1).
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgpn_bt.language.parser import CommandParser  # noqa: E402
from vgpn_bt.speech.audio import SAMPLE_RATE, PcmSource  # noqa: E402
from vgpn_bt.speech.recognizer import SpeechRecognizer  # noqa: E402
from vgpn_bt.speech.synthetic import (  # noqa: E402
    ESPEAK,
    ESPEAK_KLATT,
    FLITE_RMS,
    FLITE_SLT,
    Voice,
    add_white_noise,
    silence,
    speech_bounds,
    synthesize,
)

GOFORWARD_RAW = Path("/usr/share/pocketsphinx/test/data/goforward.raw")

COMMANDS = (
    # the paper's examples
    "go to that chair",
    "go there",
    "go to that black chair",
    "turn ninety degrees left",
    "go to the door",
    "come here",
    # more of the command language
    "go to this red table",
    "go to the big wooden desk",
    "go to that white cabinet",
    "move to the sofa",
    "go to the coffee table",
    "go to that trash can",
    "come over here",
    "go over there",
    "turn left",
    "turn right",
    "turn around",
    "turn right forty five degrees",
    "turn one hundred eighty degrees to the left",
    "move forward",
    "go back",
    "move forward two meters",
    "go backward one meter",
    "drive forward five meters",
    "stop",
    "halt",
    "please go to the fridge",
    "could you turn left please",
    "can you go to that lamp",
    "robot stop",
)

OUT_OF_GRAMMAR = (
    "what time is it",
    "hello how are you",
    "where is the kitchen",
    "the weather is nice today",
    "good morning robot",
    "tell me a joke",
    "i like my new chair",
    "bring me a cup of tea",
    "my name is john",
    "i am going home now",
    "close the door please",
    "is the door open",
    "turn on the tv",
    "sit down",
    "look at me",
    "go fetch the ball",
    "the chair is broken",
    "put it on the table",
    "open the window",
    "this is a red table",
    "we went to the park yesterday",
    "can you hear me",
    "where are my keys",
    "thank you very much",
)

PROSE = (
    "The library opens at nine in the morning and closes late in the evening. Students come to "
    "read, to write their essays and to meet their friends. On rainy days the reading room is "
    "full, and the quiet is broken only by the turning of pages and the soft hum of the lights.",
    "Our neighbours have a large garden behind the house, with apple trees, a small pond and a "
    "wooden bench where they sit in the summer. Every autumn they invite the whole street to "
    "pick the apples, and the children climb the trees while the parents make juice.",
    "To make a good soup you need fresh vegetables, a little salt, some pepper and plenty of "
    "time. Chop the onions first and let them cook slowly in butter until they are soft and "
    "golden. Then add the carrots, the potatoes and the stock, and let everything simmer.",
    "The train to the city leaves every twenty minutes from the second platform. In the "
    "morning it is crowded with people going to work, reading the news on their phones or "
    "looking out at the fields. The journey takes about forty minutes.",
    "When you start a new job, the first weeks are always the hardest. You have to learn the "
    "names of your colleagues, find out where the meeting rooms are, and understand how "
    "things are done. After a month or two, most of it feels natural.",
    "The museum has a famous collection of old maps. Some of them show the coast as sailors "
    "saw it five hundred years ago, with sea monsters drawn in the empty spaces. Visitors "
    "spend hours looking for their own town on the faded paper.",
)

ROBOT_PROSE = (
    "Our robot has been in the lab for two years now. It drives around the office, it brings "
    "the mail to the people who sit near the kitchen, and it sometimes gets stuck under a "
    "desk. Last week the robot followed the cleaner for an hour.",
    "The robot in the hall is charging again. Hey, did anyone see where the robot went? I "
    "think the robot is looking for its dock, but the new robot arm is blocking the way.",
)

VOICES = (FLITE_SLT, FLITE_RMS, ESPEAK, ESPEAK_KLATT)
NOISY_SNR_DB = 20.0


@functools.cache
def speech(text: str, voice: Voice) -> bytes:
    """``text`` said by ``voice``, synthesised once per run: every set hears the same audio."""
    return synthesize(text, voice)


@dataclass
class SetResult:
    """Numbers for one voice set."""

    name: str
    commands: int = 0
    exact: int = 0
    same_instruction: int = 0
    words: int = 0
    word_errors: int = 0
    false_rejects: int = 0
    oog: int = 0
    oog_rejected: int = 0
    oog_accepted: list[str] = field(default_factory=list)
    wake_files: int = 0
    wake_hits: int = 0
    e2e_exact: int = 0
    negative_s: float = 0.0
    false_wakes: int = 0
    robot_negative_s: float = 0.0
    robot_false_wakes: int = 0
    wake_audio_s: float = 0.0
    wake_cpu_s: float = 0.0
    audio_s: float = 0.0
    decode_s: float = 0.0
    decode_cpu_s: float = 0.0
    latencies_s: list[float] = field(default_factory=list)
    latencies_cpu_s: list[float] = field(default_factory=list)
    misses: list[str] = field(default_factory=list)

    def row(self) -> dict:
        latency = sorted(self.latencies_s)
        latency_cpu = sorted(self.latencies_cpu_s)
        hours = self.negative_s / 3600.0
        return {
            "set": self.name,
            "word_accuracy": _pct(1 - self.word_errors / self.words) if self.words else None,
            "sentences": f"{self.exact}/{self.commands}",
            "sentence_accuracy": _pct(self.exact / self.commands) if self.commands else None,
            "instructions": f"{self.same_instruction}/{self.commands}",
            "instruction_accuracy": _pct(self.same_instruction / self.commands)
            if self.commands
            else None,
            "false_rejects": self.false_rejects,
            "oog_rejected": f"{self.oog_rejected}/{self.oog}" if self.oog else None,
            "wake_hits": f"{self.wake_hits}/{self.wake_files}" if self.wake_files else None,
            "e2e_exact": f"{self.e2e_exact}/{self.wake_files}" if self.wake_files else None,
            "negative_min": round(self.negative_s / 60.0, 1),
            "false_wakes": self.false_wakes,
            "false_wakes_per_hour": round(self.false_wakes / hours, 1) if hours else None,
            "robot_prose_false_wakes": f"{self.robot_false_wakes} in "
            f"{self.robot_negative_s / 60.0:.1f} min",
            "rtf": round(self.decode_s / self.audio_s, 4) if self.audio_s else None,
            "wake_rtf_cpu": round(self.wake_cpu_s / self.wake_audio_s, 4)
            if self.wake_audio_s
            else None,
            "rtf_cpu": round(self.decode_cpu_s / self.audio_s, 4) if self.audio_s else None,
            "latency_mean_s": round(statistics.fmean(latency), 3) if latency else None,
            "latency_p95_s": round(latency[int(0.95 * (len(latency) - 1))], 3) if latency else None,
            "latency_cpu_mean_s": round(statistics.fmean(latency_cpu), 3) if latency_cpu else None,
            "latency_cpu_p95_s": round(latency_cpu[int(0.95 * (len(latency_cpu) - 1))], 3)
            if latency_cpu
            else None,
            "misses": self.misses,
            "oog_accepted": self.oog_accepted,
        }


def _pct(value: float) -> float:
    return round(100.0 * value, 1)


def _word_errors(reference: str, hypothesis: str) -> int:
    ref, hyp = reference.split(), hypothesis.split()
    row = list(range(len(hyp) + 1))
    for i, r in enumerate(ref, 1):
        previous, row[0] = row[0], i
        for j, h in enumerate(hyp, 1):
            previous, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, previous + (r != h))
    return row[-1]


class Bench:
    """Runs every measurement with one recogniser."""

    def __init__(self, *, quick: bool) -> None:
        self.quick = quick
        self.recognizer = SpeechRecognizer()
        self.parser = CommandParser()

    def _audio(self, pcm: bytes, noisy: bool, seed: int) -> bytes:
        return add_white_noise(pcm, snr_db=NOISY_SNR_DB, seed=seed) if noisy else pcm

    def _timed_transcribe(self, pcm: bytes, *, wake: bool, result: SetResult):
        began, began_cpu = time.perf_counter(), time.process_time()
        # The normalisation keeps adapting across a set, as on a robot listening all day.
        transcript = self.recognizer.transcribe(PcmSource(pcm), wake=wake, fresh=False)
        result.decode_s += time.perf_counter() - began
        result.decode_cpu_s += time.process_time() - began_cpu
        result.audio_s += len(pcm) / (2 * SAMPLE_RATE)
        return transcript

    def run_set(self, voice: Voice, *, noisy: bool) -> SetResult:
        result = SetResult(name=f"{voice.name}{' + 20 dB noise' if noisy else ''}")
        self.recognizer.reset()  # each set starts from the initial normalisation
        commands = COMMANDS[::3] if self.quick else COMMANDS
        for index, command in enumerate(commands):
            pcm = self._audio(
                silence(0.5) + speech(command, voice) + silence(0.8), noisy, index
            )
            transcript = self._timed_transcribe(pcm, wake=False, result=result)
            self._score(result, command, transcript)
        sentences = OUT_OF_GRAMMAR[::3] if self.quick else OUT_OF_GRAMMAR
        for index, sentence in enumerate(sentences):
            pcm = silence(0.5) + speech(sentence, voice) + silence(0.8)
            transcript = self._timed_transcribe(
                self._audio(pcm, noisy, 100 + index), wake=False, result=result
            )
            result.oog += 1
            if transcript.ok:
                result.oog_accepted.append(f"{sentence!r} -> {transcript.text!r}")
            else:
                result.oog_rejected += 1
        self._wake_files(result, voice, noisy=noisy, commands=commands)
        self._negatives(result, voice, noisy=noisy)
        return result

    def _score(self, result: SetResult, command: str, transcript) -> None:
        result.commands += 1
        result.words += len(command.split())
        heard = transcript.text if transcript.ok else ""
        result.word_errors += _word_errors(command, heard)
        if heard and self.parser.parse(heard).canonical == self.parser.parse(command).canonical:
            result.same_instruction += 1
        if heard == command:
            result.exact += 1
        else:
            # What the second pass heard and its margin show why a sentence was rejected.
            verdict = "" if transcript.ok else " (rejected)"
            result.misses.append(
                f"{command!r} -> {transcript.text!r}{verdict}"
                f" [lm {transcript.lm_text!r}, margin {transcript.margin}]"
            )
        if not transcript.ok and transcript.text == command:
            result.false_rejects += 1
        if transcript.endpoint_delay_s is not None:
            result.latencies_s.append(transcript.endpoint_delay_s + transcript.stt_ms / 1000.0)
            result.latencies_cpu_s.append(
                transcript.endpoint_delay_s + transcript.stt_cpu_ms / 1000.0
            )

    def _wake_files(self, result: SetResult, voice: Voice, *, noisy: bool, commands) -> None:
        phrase = speech("hey robot", voice)
        _, phrase_end = speech_bounds(phrase)
        for index, command in enumerate(commands):
            pcm = silence(1.0) + phrase + silence(0.4) + speech(command, voice) + silence(1.0)
            source = PcmSource(self._audio(pcm, noisy, 200 + index))
            self.recognizer.reset(normalisation=False)
            wake = self.recognizer.wait_for_wake(source)
            result.wake_files += 1
            if wake is None:
                continue
            if abs(wake.end_s - (1.0 + phrase_end)) < 0.3:
                result.wake_hits += 1
            transcript = self.recognizer.recognize_command(source)
            if transcript.ok and transcript.text == command:
                result.e2e_exact += 1

    def _negatives(self, result: SetResult, voice: Voice, *, noisy: bool) -> None:
        prose = PROSE[:2] if self.quick else PROSE
        for texts, robot in ((prose, False), (ROBOT_PROSE, True)):
            pcm = b"".join(speech(t, voice) + silence(0.6) for t in texts)
            pcm = self._audio(pcm, noisy, 300 + robot)
            seconds = len(pcm) / (2 * SAMPLE_RATE)
            source = PcmSource(pcm)
            self.recognizer.reset(normalisation=False)
            fires = 0
            began_cpu = time.process_time()
            while self.recognizer.wait_for_wake(source) is not None:
                fires += 1
            result.wake_cpu_s += time.process_time() - began_cpu
            result.wake_audio_s += seconds
            if robot:
                result.robot_negative_s += seconds
                result.robot_false_wakes += fires
            else:
                result.negative_s += seconds
                result.false_wakes += fires

    def human(self) -> SetResult:
        result = SetResult(name="human goforward.raw")
        pcm = PcmSource.from_raw_file(GOFORWARD_RAW).pcm
        transcript = self._timed_transcribe(pcm, wake=False, result=result)
        self._score(result, "go forward ten meters", transcript)
        return result


def _markdown(rows: list[dict]) -> str:
    header = (
        "| set | word acc % | sentences | instructions | false rejects | out-of-grammar rejected | "
        "wake hits | wake+command exact | false wakes (min of prose) | per hour | 'robot' prose | "
        "RTF wall / CPU | wake-search RTF CPU | latency wall mean / p95 s | "
        "latency CPU mean / p95 s |"
    )
    lines = [header, "|" + "---|" * 15]
    for r in rows:
        lines.append(
            f"| {r['set']} | {r['word_accuracy']} | {r['sentences']} ({r['sentence_accuracy']} %)"
            f" | {r['instructions']} | {r['false_rejects']} | {r['oog_rejected'] or '-'} | "
            f"{r['wake_hits'] or '-'} | "
            f"{r['e2e_exact'] or '-'} | {r['false_wakes']} ({r['negative_min']}) | "
            f"{r['false_wakes_per_hour'] if r['false_wakes_per_hour'] is not None else '-'} | "
            f"{r['robot_prose_false_wakes']} | {r['rtf']} / {r['rtf_cpu']} | {r['wake_rtf_cpu']} | "
            f"{r['latency_mean_s']} / {r['latency_p95_s']} | "
            f"{r['latency_cpu_mean_s']} / {r['latency_cpu_p95_s']} |"
        )
    return "\n".join(lines)


def print_misses(rows: list[dict], *, label) -> None:
    """The commands heard wrong and the non-commands accepted, each under ``label(row)``."""
    print("\nMisses (commands):")
    for r in rows:
        for miss in r["misses"]:
            print(f"- {label(r)}: {miss}")
    print("\nOut-of-grammar sentences accepted:")
    for r in rows:
        for accepted in r["oog_accepted"]:
            print(f"- {label(r)}: {accepted}")


def _targets(rows: list[dict]) -> list[str]:
    by_name = {r["set"]: r for r in rows}
    clean = [by_name[v.name] for v in (FLITE_SLT, FLITE_RMS)]
    noisy = [by_name[f"{v.name} + 20 dB noise"] for v in (FLITE_SLT, FLITE_RMS)]
    all_rows = [r for r in rows if r["rtf"] is not None]
    worst_rtf = max(r["rtf_cpu"] for r in all_rows)
    latencies = [r["latency_cpu_p95_s"] for r in all_rows if r["latency_cpu_p95_s"] is not None]
    checks = [
        ("sentences, clean flite >= 97 %", min(r["sentence_accuracy"] for r in clean), 97.0, True),
        ("sentences, flite at 20 dB >= 85 %", min(r["sentence_accuracy"] for r in noisy), 85.0,
         True),
        ("false wakes on clean prose == 0", sum(by_name[v.name]["false_wakes"] for v in VOICES),
         0, False),
        ("RTF <= 0.05 (worst set, CPU time, both passes)", worst_rtf, 0.05, False),
        ("end of speech -> text <= 0.4 s (worst p95, CPU time)", max(latencies), 0.4, False),
    ]  # fmt: skip
    lines = []
    for name, value, target, at_least in checks:
        met = value >= target if at_least else value <= target
        lines.append(f"- {name}: {value} -> {'met' if met else 'MISSED'}")
    return lines


def wake_sweep(thresholds: tuple[float, ...], *, quick: bool) -> list[dict]:
    """Wake hits and false wakes per threshold, clean and noisy, every voice (no second pass)."""
    rows = []

    commands = COMMANDS[::3] if quick else COMMANDS
    for threshold in thresholds:
        recognizer = SpeechRecognizer(wake_threshold=threshold, second_pass=False)
        for noisy in (False, True):
            hits = files = fires = 0
            seconds = 0.0
            for voice in VOICES:
                phrase = speech("hey robot", voice)
                _, end = speech_bounds(phrase)
                for index, command in enumerate(commands):
                    pcm = silence(1.0) + phrase + silence(0.4) + speech(command, voice)
                    pcm += silence(1.0)
                    if noisy:
                        pcm = add_white_noise(pcm, snr_db=NOISY_SNR_DB, seed=200 + index)
                    recognizer.reset()
                    wake = recognizer.wait_for_wake(PcmSource(pcm))
                    files += 1
                    hits += wake is not None and abs(wake.end_s - (1.0 + end)) < 0.3
                pcm = b"".join(speech(t, voice) + silence(0.6) for t in PROSE)
                if noisy:
                    pcm = add_white_noise(pcm, snr_db=NOISY_SNR_DB, seed=300)
                seconds += len(pcm) / (2 * SAMPLE_RATE)
                source = PcmSource(pcm)
                recognizer.reset()
                while recognizer.wait_for_wake(source) is not None:
                    fires += 1
            rows.append({"threshold": threshold, "noise": "20 dB" if noisy else "clean",
                         "hits": f"{hits}/{files}", "false_wakes": fires,
                         "prose_min": round(seconds / 60, 1),
                         "per_hour": round(fires / (seconds / 3600), 1)})  # fmt: skip
            print(f"done: threshold {threshold:g} {rows[-1]['noise']}", file=sys.stderr)
    return rows


def main() -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--json", action="store_true", help="print one JSON object")
    options.add_argument("--quick", action="store_true", help="a third of the sentences")
    options.add_argument(
        "--wake-sweep", action="store_true", help="only wake hits / false wakes per threshold"
    )
    args = options.parse_args()
    if args.wake_sweep:
        rows = wake_sweep((1e-30, 1e-35, 1e-40, 1e-45), quick=args.quick)
        if args.json:
            json.dump({"wake_sweep": rows}, sys.stdout, indent=1)
            print()
            return 0
        print("| threshold | audio | wake hits | false wakes | prose min | per hour |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['threshold']:g} | {r['noise']} | {r['hits']} | {r['false_wakes']} | "
                  f"{r['prose_min']} | {r['per_hour']} |")  # fmt: skip
        return 0
    bench = Bench(quick=args.quick)
    began = time.perf_counter()
    rows = []
    for noisy in (False, True):
        for voice in VOICES:
            rows.append(bench.run_set(voice, noisy=noisy).row())
            print(f"done: {rows[-1]['set']}", file=sys.stderr, flush=True)
    rows.append(bench.human().row())
    report = {
        "rows": rows,
        "targets": _targets(rows),
        "seconds": round(time.perf_counter() - began),
    }
    if args.json:
        json.dump(report, sys.stdout, indent=1)
        print()
        return 0
    print(_markdown(rows))
    print("\nTargets:")
    print("\n".join(report["targets"]))
    print_misses(rows, label=lambda r: r["set"])
    print(f"\n({report['seconds']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
