# SPDX-License-Identifier: GPL-3.0-or-later
"""Export the sample model (examples/sample/building.blend) as OBJ, world transforms applied, for the GUI test.

The workflow test starts from Blender's default file and imports the model as a user brings one from another
program (File > Import > Wavefront OBJ), so it exercises the add-on on a mesh it did not make.

    python tests/gui/export_sample_model.py OUT.obj
"""

import os
import sys

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = sys.argv[-1]
bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "examples", "sample", "building.blend"))
for ob in bpy.context.scene.objects:
    ob.select_set(ob.type == 'MESH')
bpy.ops.wm.obj_export(filepath=out, export_selected_objects=True, apply_modifiers=True, export_materials=False,
                      export_uv=True, export_normals=False, forward_axis='Y', up_axis='Z')
print("exported", out)
