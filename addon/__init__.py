"""Footplant for Blender: import Kinect takes as armatures, detect foot plants with a learned model, label
and retrain, lock feet. The engine (Rust, the `footplant` wheel) does every computation; this package turns
its results into Blender data (core/ plans it without bpy, blender/ applies it)."""

bl_info = {  # read by Blender < 4.2 (Debian's 3.4 runs the headless scripts); 4.2+ reads the manifest
    "name": "Footplant",
    "author": "footplant",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > Kinect Take; 3D View > Sidebar > Footplant",
    "description": "Foot-plant detection and foot locking for Kinect and mocap takes",
    "category": "Animation",
}

import bpy  # noqa: E402

from .blender import operators, ui  # noqa: E402

CLASSES = ui.CLASSES + operators.CLASSES


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    for menu, fn in ui.MENUS:
        getattr(bpy.types, menu).append(fn)


def unregister():
    for menu, fn in reversed(ui.MENUS):
        getattr(bpy.types, menu).remove(fn)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
