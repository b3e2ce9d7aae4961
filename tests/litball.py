"""A lit sphere scene written into a folder (plain functions, not fixtures): the small scene
that the output-path and input-path tests render."""

from __future__ import annotations

from pathlib import Path

from generator.cli import main as generator_main


def lit_ball_scene(folder: Path, slices: int, size: tuple[int, int], copies: int = 1) -> Path:
    """``folder/s.xml``: a ``slices`` x ``slices``/2 sphere lit by a point light, at ``size``;
    with ``copies`` > 1, that many balls, each its own file (hard links: read once each)."""
    import os

    assert generator_main(["sphere", "1", str(slices), str(max(2, slices // 2)),
                           str(folder / "ball.3d")]) == 0
    names = ["ball.3d"]
    for k in range(1, copies):
        os.link(folder / "ball.3d", folder / f"ball_{k}.3d")
        names.append(f"ball_{k}.3d")
    models = "".join(f"<model file='{name}'/>" for name in names)
    (folder / "s.xml").write_text(
        f"<world><window width='{size[0]}' height='{size[1]}'/><camera><position x='0' y='0' "
        "z='4'/><lookAt x='0' y='0' z='0'/></camera><lights><light type='point' posX='2' "
        f"posY='3' posZ='4'/></lights><group><models>{models}</models></group></world>")
    return folder / "s.xml"
