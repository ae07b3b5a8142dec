"""`vgpn pose` and `vgpn models fetch` through the real command line."""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest
from PIL import Image
from skimage import data


def run_vgpn(*args: str, models_dir=None) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if models_dir is not None:
        env["VGPN_MODELS"] = str(models_dir)
    return subprocess.run(
        [sys.executable, "-m", "vgpn_bt", *args], capture_output=True, text=True, timeout=90,
        env=env,
    )  # fmt: skip


@pytest.mark.timeout(120)
def test_pose_prints_people_and_draws_them(pose_model, tmp_path):
    photo = tmp_path / "astronaut.png"
    Image.fromarray(data.astronaut()).save(photo)
    out = tmp_path / "drawn.png"
    result = run_vgpn("pose", str(photo), "--out", str(out), "--json",
                      models_dir=pose_model.path.parent)  # fmt: skip
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["model"] == "openpose-mobilenet-thin"
    assert payload["ms"] > 0
    (person,) = payload["people"]
    assert set(person) == {"score", "keypoints"}
    assert len(person["keypoints"]) == 18
    u, v, confidence = person["keypoints"]["right_eye"]
    assert abs(u - 201) < 6 and abs(v - 101) < 6 and 0 < confidence <= 1
    assert person["keypoints"]["left_ankle"] is None
    drawn = np.asarray(Image.open(out).convert("RGB"))
    assert drawn.shape == (512, 512, 3)
    assert (drawn != data.astronaut()).any(axis=2).sum() > 500  # skeleton lines were drawn


def test_pose_refuses_unreadable_images(tmp_path):
    bogus = tmp_path / "photo.png"
    bogus.write_bytes(b"\x89PNG but not really")
    result = run_vgpn("pose", str(bogus), "--json")
    assert result.returncode == 2
    assert "photo.png" in json.loads(result.stdout)["error"]
    missing = run_vgpn("pose", str(tmp_path / "nothing.jpg"))
    assert missing.returncode == 2 and "nothing.jpg: no such file" in missing.stderr


def test_pose_without_the_model_says_how_to_fetch_it(tmp_path):
    photo = tmp_path / "grey.png"
    Image.new("RGB", (64, 48), (128, 128, 128)).save(photo)
    result = run_vgpn("pose", str(photo), "--json", models_dir=tmp_path / "empty")
    assert result.returncode == 1
    assert "vgpn models fetch" in json.loads(result.stdout)["error"]


def test_models_fetch_reports_the_cached_model(pose_model):
    result = run_vgpn("models", "fetch", "--json", models_dir=pose_model.path.parent)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {
        "model": "openpose-mobilenet-thin",
        "path": str(pose_model.path),
        "sha256": pose_model.sha256,
    }
    assert "present" in result.stderr


def test_models_fetch_refuses_a_wrong_hash_file(tmp_path):
    fake = tmp_path / "graph_opt.pb"
    fake.write_bytes(b"\x0a\x03abc")
    result = run_vgpn("models", "fetch", "--from", str(fake), "--json", models_dir=tmp_path / "m")
    assert result.returncode == 2
    assert "sha256" in json.loads(result.stdout)["error"]
    assert not (tmp_path / "m").exists()


def png_header_only(width: int, height: int) -> bytes:
    """A PNG that claims ``width`` x ``height`` grey pixels and holds none (a bomb's header)."""
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body))

    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IEND", b"")


@pytest.mark.parametrize(("side", "refusal"), [
    # 10000^2 trips only Pillow's warning, then our limit (Pillow's MAX_IMAGE_PIXELS)...
    (10_000, f"more than the {Image.MAX_IMAGE_PIXELS} pixels accepted: 10000x10000"),
    # ...20000^2 Pillow's DecompressionBombError (twice that), which the message says.
    (20_000, "beyond Pillow's decompression-bomb limit (Image size (400000000 pixels) exceeds"),
])
def test_pose_refuses_a_huge_image_from_its_header(tmp_path, side, refusal):
    photo = tmp_path / "huge.png"
    photo.write_bytes(png_header_only(side, side))
    result = run_vgpn("pose", str(photo))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1, result.stderr
    assert f"{photo}: {refusal}" in result.stderr


def test_pose_takes_its_pixel_limit_from_pillow(tmp_path, monkeypatch, capsys):
    from vgpn_bt.cli import main

    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1000)  # a setting of Pillow's, not ours
    photo = tmp_path / "small.png"
    photo.write_bytes(png_header_only(40, 40))
    assert main(["pose", str(photo)]) == 2
    assert f"{photo}: more than the 1000 pixels accepted: 40x40" in capsys.readouterr().err
