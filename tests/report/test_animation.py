"""The GIF of a run: one frame per chosen sample, the maps of the maps file, robots moving."""

import numpy as np
import pytest
from PIL import Image

from adaptsamp.report.animation import DPI, SIZE_IN, animate_run, frame_samples
from adaptsamp.study import ConfigError


@pytest.fixture(scope="module")
def dvp(study):
    return study.run(study.representative("DVP", "MaxVar"))


@pytest.mark.slow
@pytest.mark.parametrize("every", [1, 4])
def test_gif_has_a_frame_per_chosen_sample(dvp, tmp_path, every):
    n = int(dvp.rows["sample"].iloc[-1])
    expected = [s for s in range(1, n + 1) if s % every == 0]
    expected += [] if expected and expected[-1] == n else [n]
    assert frame_samples(dvp, every) == expected
    out = tmp_path / "run.gif"
    assert animate_run(dvp, out, every=every) == len(expected)
    with Image.open(out) as gif:
        assert gif.format == "GIF"
        assert gif.n_frames == len(expected)
        assert gif.size == (round(SIZE_IN[0] * DPI), round(SIZE_IN[1] * DPI))
        frames = []
        for k in (0, gif.n_frames - 1):
            gif.seek(k)
            frames.append(np.asarray(gif.convert("RGB")))
    assert (frames[0] != frames[1]).any()  # the maps and the robots have moved
    assert not list(tmp_path.glob(".*"))  # written through a temporary file, renamed


def test_every_must_be_a_positive_whole_number(dvp):
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ConfigError, match="--every"):
            frame_samples(dvp, bad)


def test_fps_must_be_positive_and_finite(dvp, tmp_path):
    for bad in (0, float("nan"), float("inf")):
        with pytest.raises(ConfigError, match="--fps"):
            animate_run(dvp, tmp_path / "x.gif", fps=bad)
    assert not list(tmp_path.iterdir())
