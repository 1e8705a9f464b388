"""PNG writing: the pixels come back exactly, the bytes do not depend on the run, and no
temporary file is left beside the picture."""

from __future__ import annotations

import numpy as np
from PIL import Image

from cadgen.figures import write_png


def test_write_png_keeps_the_pixels_and_is_deterministic(tmp_path):
    rng = np.random.default_rng(2)
    rgb = rng.integers(0, 256, size=(30, 40, 3), dtype=np.uint8)
    flipped = rgb[::-1]  # a renderer's image read bottom-up: not C-contiguous
    a, b = write_png(flipped, tmp_path / "a.png"), write_png(flipped, tmp_path / "b.png")
    with Image.open(a) as img:
        assert img.mode == "RGB"
        assert np.array_equal(np.asarray(img), flipped)
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.png"]
