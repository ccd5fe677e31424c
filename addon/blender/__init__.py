"""The bpy half of the add-on: applying plans to Blender data. No parsing, no numerics."""
