"""bpy-free half of the add-on: names, bone presets and write plans as plain data (no bpy, no mathutils).

Everything here is importable and testable with plain Python; the operators in the package above apply the
plans to Blender data.
"""
