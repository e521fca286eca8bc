"""Render a run's last snapshot from its LAMMPS dump with OVITO's software renderer (no
display needed): the vertical slab |y| < 1.5 d, coloured by v_z from -0.3 to +0.3 m/s,
viewed along y. docs/figures/deep_baseline_ovito.png was made by

    python -m analysis.export runs/deep_baseline --format dump --out /tmp/deep_dump
    python docs/figures/render_ovito.py /tmp/deep_dump/particles.dump docs/figures/deep_baseline_ovito.png
"""
import sys

from ovito.io import import_file
from ovito.modifiers import ColorCodingModifier, DeleteSelectedModifier, ExpressionSelectionModifier
from ovito.vis import TachyonRenderer, Viewport

dump, out = sys.argv[1], sys.argv[2]
pipe = import_file(dump)
frame = pipe.source.num_frames - 1
pipe.modifiers.append(ExpressionSelectionModifier(expression="abs(Position.Y) > 0.0018"))
pipe.modifiers.append(DeleteSelectedModifier())
pipe.modifiers.append(ColorCodingModifier(property="Velocity.Z", start_value=-0.3, end_value=0.3,
                                          gradient=ColorCodingModifier.BlueWhiteRed()))
data = pipe.compute(frame)
print("frame", frame, "particles shown", data.particles.count, "time", data.attributes.get("Time"))
pipe.add_to_scene()
cell = data.cell
if cell is not None:
    cell.vis.enabled = False
vp = Viewport(type=Viewport.Type.Front)
vp.zoom_all()
vp.render_image(size=(700, 1100), filename=out, frame=frame, renderer=TachyonRenderer(ambient_occlusion=False))
print("wrote", out)
