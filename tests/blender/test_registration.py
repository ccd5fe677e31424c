"""Registration is symmetric: unregister removes every class and menu entry; register again works."""

import bpy

import addon
from addon.blender import ui


def ours():
    return {c.bl_idname for c in addon.CLASSES if hasattr(c, "bl_idname")}


def registered_types():
    return {name for name in dir(bpy.types) if name.startswith(("FOOTPLANT_", "VIEW3D_PT_footplant"))}


def menu_fns(menu):
    draw = getattr(bpy.types, menu).draw
    return list(getattr(draw, "_draw_funcs", []))


def test_unregister_then_register_again():
    assert hasattr(bpy.ops.footplant, "detect") and registered_types()
    before = {m: len(menu_fns(m)) for m, _ in ui.MENUS}
    addon.unregister()
    try:
        assert not registered_types(), registered_types()
        for menu, fn in ui.MENUS:
            assert fn not in menu_fns(menu)
            assert len(menu_fns(menu)) == before[menu] - 1 or before[menu] == 0
        try:
            bpy.ops.footplant.detect.get_rna_type()
            raise AssertionError("footplant.detect still registered")
        except KeyError:
            pass
    finally:
        addon.register()
    assert registered_types()
    for menu, fn in ui.MENUS:
        assert menu_fns(menu).count(fn) == 1
    assert bpy.ops.footplant.import_take.get_rna_type() is not None


def test_every_operator_has_a_tooltip_and_described_properties():
    for cls in addon.CLASSES:
        if not issubclass(cls, bpy.types.Operator):
            continue
        assert cls.__doc__ and len(cls.__doc__.strip()) > 20, cls.__name__
        mod, op = cls.bl_idname.split(".")
        rna = getattr(getattr(bpy.ops, mod), op).get_rna_type().properties
        for name in cls.__annotations__:
            if name != "filter_glob":
                assert rna[name].description, f"{cls.__name__}.{name} has no description"
