"""The animation (analysis/animate.py) from a run's frames: GIF through Pillow, MP4 through
imageio-ffmpeg's ffmpeg; each frame is a picture of the frame's slab."""

import numpy as np
import pytest
from PIL import Image

from analysis.animate import ffmpeg_path, frame_slices, main, read_frames


def test_gif_has_one_picture_per_frame(tiny_run, tmp_path, capsys):
    out = tmp_path / "tiny.gif"
    assert main([str(tiny_run), "--out", str(out), "--fps", "5", "--dpi", "50"]) == 0
    frames = read_frames(tiny_run)
    with Image.open(out) as gif:
        assert gif.n_frames == frames.sizes["frame"]
        gif.seek(gif.n_frames - 1)
        picture = np.asarray(gif.convert("RGB"))
    assert picture.std() > 10  # not a blank picture
    assert "frames" in capsys.readouterr().out


def test_mp4_and_the_frame_selection(tiny_run, tmp_path):
    if ffmpeg_path() is None:
        pytest.skip("no ffmpeg: pip install imageio-ffmpeg (in the test extra)")
    out = tmp_path / "tiny.mp4"
    # dpi 73: an odd width and height, which the encoder's pixel format cannot take unpadded
    assert main([str(tiny_run), "--out", str(out), "--periods", "0.1:0.3", "--every", "2", "--dpi", "73"]) == 0
    with open(out, "rb") as f:
        assert f.read(12)[4:8] == b"ftyp"  # an MP4 container
    frames = read_frames(tiny_run)
    assert sum(s.stop - s.start for s in frame_slices(frames)) == frames.sizes["slab"]


def test_bad_input_exit_2(tmp_path, tiny_run, capsys):
    assert main([str(tmp_path), "--out", str(tmp_path / "a.gif")]) == 2
    assert main([str(tiny_run), "--out", str(tmp_path / "a.avi")]) == 2
    assert main([str(tiny_run), "--out", str(tmp_path / "a.gif"), "--periods", "5:6"]) == 2
    err = capsys.readouterr().err
    assert "not a run directory" in err and ".mp4 or .gif" in err and "no frames" in err
