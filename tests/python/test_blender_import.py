"""Exports open in Blender's own BVH importer (headless `blender`, Debian's package): the clip
retargeted onto the dataset skeleton and the clip sent back onto the user's rig, each with
every joint as a bone, every frame and its frame rate. Skipped, saying so, where no Blender
is installed (apt-get install blender)."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from training.__main__ import main
from training.data.bvh import parse_bvh

REPO = Path(__file__).resolve().parents[2]
BLENDER = shutil.which("blender")
pytestmark = pytest.mark.skipif(
    BLENDER is None,
    reason="no `blender` on PATH (apt-get install blender): the Blender "
    "import of exported BVH files is not checked here",
)

# Debian's Blender 3.4 importer opens files in mode 'rU', which Python 3.11 refuses; the
# harness drops the 'U' (the reading is otherwise Blender's own).
IMPORT = """
import builtins, bpy, json, sys
_open = builtins.open
builtins.open = lambda f, mode='r', *a, **k: _open(f, mode.replace('U', ''), *a, **k)
bpy.ops.import_anim.bvh(filepath=sys.argv[-1], update_scene_fps=True, update_scene_duration=True)
arm = [o for o in bpy.data.objects if o.type == 'ARMATURE'][0]
scene = bpy.context.scene
print('RESULT ' + json.dumps({'bones': [b.name for b in arm.data.bones], 'fps': scene.render.fps / scene.render.fps_base,
                              'frames': arm.animation_data.action.frame_range[1] - arm.animation_data.action.frame_range[0] + 1}))
"""


def blender_import(path: Path) -> dict:
    done = subprocess.run(
        [BLENDER, "-b", "--factory-startup", "--python-expr", IMPORT, "--", str(path)],
        capture_output=True,
        text=True,
        timeout=900,
    )  # a hang guard, not a time limit
    line = next((l for l in done.stdout.splitlines() if l.startswith("RESULT ")), None)
    assert line is not None, f"Blender did not import {path}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    return json.loads(line.removeprefix("RESULT "))


@pytest.mark.parametrize("name", ["mixamo-tpose", "humanik-zup-metres"])
def test_blender_opens_the_retargeted_clip_and_the_clip_sent_back(tmp_path, name, capsys):
    source = REPO / f"tests/fixtures/retarget/{name}.bvh"
    on_dataset, back = tmp_path / "on-dataset.bvh", tmp_path / "back.bvh"
    main(["retarget", str(source), "--out", str(on_dataset)])
    main(["retarget", str(source), "--out", str(back), "--back", str(on_dataset)])
    capsys.readouterr()
    for path in (on_dataset, back):
        bvh = parse_bvh(path.read_text(), path.name)
        seen = blender_import(path)
        assert seen["bones"] == bvh.names, path.name
        assert seen["frames"] == bvh.num_frames and seen["fps"] == pytest.approx(1 / bvh.frame_time, rel=1e-3)
