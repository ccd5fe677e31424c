"""Where the engine comes from. Installed as an extension, Blender put the bundled `footplant` wheel on
sys.path; from a checkout (tests, blender_scripts/) the caller has made the built wheel importable. The add-on
never computes anything itself: every number comes from this module."""

from __future__ import annotations


class EngineMissing(RuntimeError):
    pass


def fp():
    try:
        import footplant
    except ImportError as e:  # pragma: no cover - depends on the install
        raise EngineMissing(
            "the footplant engine (Python wheel) is not importable: install the extension zip, or build the "
            "wheel with `maturin build --release` and run from a checkout (blender_scripts/README.md)"
        ) from e
    return footplant
