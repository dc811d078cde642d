"""Run inside Blender (blender -b --factory-startup --python read_passes.py -- ...):
load a snell EXR, print the sockets of a compositor Image node, and write each
named pass back out through the compositor as an RGBA float EXR, so the test can
compare what Blender read with what snell wrote.

Arguments after `--`: EXR, output folder, width, height, optionally
`colorspace=NAME` (the image's input colour space), then pass socket names..."""

import json
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1 :]
path, outdir, width, height = args[0], args[1], int(args[2]), int(args[3])
image = bpy.data.images.load(path)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.samples = 1
scene.render.resolution_x, scene.render.resolution_y = width, height
scene.render.resolution_percentage = 100
settings = scene.render.image_settings
settings.file_format = "OPEN_EXR"
settings.color_depth = "32"
settings.exr_codec = "NONE"
settings.color_mode = "RGBA"
scene.view_settings.view_transform = "Standard"
scene.use_nodes = True
tree = scene.node_tree
for n in list(tree.nodes):
    tree.nodes.remove(n)
if args[4:5] and args[4].startswith("colorspace="):
    image.colorspace_settings.name = args.pop(4).split("=", 1)[1]
node = tree.nodes.new("CompositorNodeImage")
node.image = image
composite = tree.nodes.new("CompositorNodeComposite")
composite.use_alpha = True
print("SNELL-SOCKETS " + json.dumps([o.name for o in node.outputs]))
for name in args[4:]:
    tree.links.new(node.outputs[name], composite.inputs[0])
    scene.render.filepath = f"{outdir}/{name}.exr"
    bpy.ops.render.render(write_still=True)
