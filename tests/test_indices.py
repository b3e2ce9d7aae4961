"""engine.core.indices.distinct: np.unique's answer for small non-negative integers, without
numpy.ma -- which a first frame then never imports."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from engine.core.indices import distinct


@given(hnp.arrays(st.sampled_from([np.int64, np.int32, np.uint8, np.uint32]),
                  hnp.array_shapes(min_dims=0, max_dims=2, min_side=0, max_side=40),
                  elements=st.integers(0, 200)))
def test_distinct_is_numpys_unique(values):
    got = distinct(values)
    assert got.dtype == np.int64
    assert got.tolist() == np.unique(values).tolist()


def test_a_gl_first_frame_of_paths_and_textures_never_imports_numpy_ma(tmp_path):
    """numpy.ma's import was 10-15 ms of the solar system's first frame on gl (np.unique asks
    it whether an array is masked).  (The soft backend's numba kernels import it themselves,
    when they look at their arguments' types.)"""
    from PIL import Image

    from engine.io import write_3d
    from generator.registry import default_registry

    write_3d(tmp_path / "ball.3d", default_registry().get("sphere")(radius=1, slices=16,
                                                                   stacks=8))
    Image.new("RGB", (8, 8), (200, 40, 40)).save(tmp_path / "red.png")
    points = "".join(f'<point x="{5 * np.cos(a):.4f}" y="0" z="{5 * np.sin(a):.4f}"/>'
                     for a in np.linspace(0, 2 * np.pi, 8, endpoint=False))
    (tmp_path / "s.xml").write_text(
        '<world><window width="96" height="64"/><camera><position x="6" y="8" z="10"/>'
        '<lookAt x="0" y="0" z="0"/></camera><lights><light type="point" posx="0" posy="9" '
        'posz="0"/></lights><group><models><model file="ball.3d"><texture file="red.png"/>'
        '</model></models><group><transform><translate time="5">' + points +
        '</translate></transform><models><model file="ball.3d"/></models></group></group>'
        '</world>')
    code = ("import sys\n"
            "from engine.cli import main\n"
            "for backend in ('gl',):\n"
            f"    assert main(['render', {str(tmp_path / 's.xml')!r}, '-o', "
            f"{str(tmp_path)!r} + '/out_' + backend + '.png', '--backend', backend]) == 0\n"
            "print('numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env=dict(os.environ))
    assert out.stdout.split()[-1:] == ["False"], out.stdout + out.stderr
