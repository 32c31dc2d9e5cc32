"""footfall for Blender: bakes foot placement onto an armature's action.

Install the zip the build makes (build/blender/footfall_blender.zip: Edit > Preferences >
Add-ons > Install...), start a footfall-server, then in the 3D View's sidebar (N), tab
"footfall": the server address, the collection of ground meshes, the armature, its legs (foot
bone, toe bone, optional IK target bone and contact property) and the hips bone, then "Bake Foot
Placement". Needs Blender's Python to import grpc and numpy (Debian: python3-grpcio, python3-numpy;
the footfall client package and its stubs ship inside this add-on, in vendor/).
"""

bl_info = {
    "name": "footfall: Bake Foot Placement",
    "author": "footfall",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > footfall",
    "description": "Keys IK targets (or feet) and the hips so that feet rest on the ground "
    "meshes of a collection, corrected by a footfall server",
    "category": "Animation",
}

import os
import sys

_VENDOR = os.path.join(os.path.dirname(__file__), "vendor")
if os.path.isdir(_VENDOR) and _VENDOR not in sys.path:
    sys.path.insert(0, _VENDOR)  # the footfall client package, with its generated stubs

from . import ui  # noqa: E402


def register() -> None:
    ui.register()


def unregister() -> None:
    ui.unregister()
