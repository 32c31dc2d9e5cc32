"""The add-on's settings (scene.footfall), its panel and the "Bake Foot Placement" operator."""


import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

import footfall

from . import bake


class FootfallLeg(bpy.types.PropertyGroup):
    foot_bone: StringProperty(name="Foot", description="Foot bone: its head is the ankle joint")
    toe_bone: StringProperty(
        name="Toe",
        description="Toe bone: its head is the toe base "
        "(the toes algorithm); empty: the ankle algorithm",
    )
    ik_target_bone: StringProperty(
        name="IK target",
        description="Keyed instead of the foot "
        "(the IK goal of the leg); empty: the foot bone is keyed",
    )
    contact_property: StringProperty(
        name="Contact",
        description="Custom property of the "
        "armature object with the contact curve 0..1 (the seed's "
        "LeftFootIK / RightFootIK); empty: derived by the server",
    )


def _armature_poll(_self, obj) -> bool:
    return obj.type == "ARMATURE"


class FootfallSettings(bpy.types.PropertyGroup):
    server: StringProperty(
        name="Server",
        default="127.0.0.1:50051",
        description="footfall-server address: host:port or unix:/path",
    )
    auth_token: StringProperty(
        name="Token",
        subtype="PASSWORD",
        description="Bearer token when the server has --auth-token-file",
    )
    tls_root_certs_file: StringProperty(
        name="CA file",
        subtype="FILE_PATH",
        description="PEM CA that signed the server's " "certificate: TLS on (empty: plaintext)",
    )
    level_id: StringProperty(name="Level id", default="blender")
    ground: PointerProperty(
        name="Ground",
        type=bpy.types.Collection,
        description="Collection of ground meshes (evaluated, world space); "
        "layers from the custom property footfall_layer of each object or "
        "collection",
    )
    armature: PointerProperty(name="Armature", type=bpy.types.Object, poll=_armature_poll)
    hips_bone: StringProperty(name="Hips", description="Bone keyed with the pelvis offset")
    root_bone: StringProperty(
        name="Root",
        description="The character's root (capsule bottom "
        "center); empty: under the hips on the armature's floor",
    )
    legs: CollectionProperty(type=FootfallLeg)
    algorithm: EnumProperty(
        name="Algorithm",
        default="UNSPECIFIED",
        items=[
            ("UNSPECIFIED", "Server default", "Toes when a toe bone is given, else ankle"),
            ("ANKLE", "Ankle", "One ray under the ankle"),
            ("TOES", "Toes", "Ray under the toe base, ankle reconstructed"),
        ],
    )
    foot_height_m: FloatProperty(
        name="Ankle height",
        default=0.08,
        min=0.0,
        max=0.5,
        unit="LENGTH",
        description="Ankle joint above the sole",
    )
    toe_height_m: FloatProperty(
        name="Toe height",
        default=0.03,
        min=0.0,
        max=0.5,
        unit="LENGTH",
        description="Toe base above the sole",
    )
    smoothing_hz: FloatProperty(
        name="Smoothing (Hz)",
        default=20.0,
        min=0.0,
        max=1000.0,
        description="Critically damped smoothing over frames; 0 = off",
    )
    foot_lock: BoolProperty(
        name="Foot lock", default=True, description="Pin planted feet until they lift or drift"
    )
    pelvis: BoolProperty(name="Pelvis", default=True, description="Key the hips offset")
    keep_original_action: BoolProperty(
        name="Keep original action",
        default=True,
        description="Key into a copy of the action " "(<name>.footfall)",
    )
    timeout_s: FloatProperty(name="Timeout (s)", default=10.0, min=0.1)
    active_leg: IntProperty(default=0)

    def solver_settings(self) -> footfall.SolverSettings:
        return footfall.SolverSettings(
            algorithm=footfall.Algorithm[self.algorithm],
            foot_height_m=self.foot_height_m,
            toe_height_m=self.toe_height_m,
            smoothing_hz=self.smoothing_hz,
            foot_lock=self.foot_lock,
            pelvis=self.pelvis,
        )

    def legs_list(self) -> list[bake.Leg]:
        return [
            bake.Leg(l.foot_bone, l.toe_bone, l.ik_target_bone, l.contact_property)
            for l in self.legs
            if l.foot_bone
        ]

    def connect(self) -> footfall.Client:
        options = {"auth_token": self.auth_token}
        if self.tls_root_certs_file:
            with open(bpy.path.abspath(self.tls_root_certs_file), "rb") as f:
                options["tls_root_certs_pem"] = f.read()
        return footfall.Client(self.server, **options)


class FOOTFALL_OT_add_leg(bpy.types.Operator):
    bl_idname = "footfall.add_leg"
    bl_label = "Add Leg"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        context.scene.footfall.legs.add()
        return {"FINISHED"}


class FOOTFALL_OT_remove_leg(bpy.types.Operator):
    bl_idname = "footfall.remove_leg"
    bl_label = "Remove Leg"
    bl_options = {"REGISTER", "UNDO"}
    index: IntProperty()

    def execute(self, context):
        context.scene.footfall.legs.remove(self.index)
        return {"FINISHED"}


class FOOTFALL_OT_bake_foot_placement(bpy.types.Operator):
    """Upload the ground collection, stream every frame of the armature's action to footfall and
    key the IK targets (or feet) and the hips with the answers"""

    bl_idname = "footfall.bake_foot_placement"
    bl_label = "Bake Foot Placement"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        s = context.scene.footfall
        return s.armature is not None and s.ground is not None and any(l.foot_bone for l in s.legs)

    def execute(self, context):
        s = context.scene.footfall
        wm = context.window_manager
        wm.progress_begin(0, 1000)
        try:
            client = s.connect()
            level = bake.upload_collection(
                client, s.level_id, s.ground, context.evaluated_depsgraph_get()
            )
            report = bake.bake(
                context,
                client,
                s.level_id,
                s.armature,
                s.legs_list(),
                hips_bone=s.hips_bone if s.pelvis else "",
                root_bone=s.root_bone,
                settings=s.solver_settings(),
                keep_original_action=s.keep_original_action,
                progress=lambda t: wm.progress_update(int(t * 1000)),
            )
            client.close()
        except footfall.FootfallError as e:
            # The server is away, refused the token, the level or a setting: nothing is keyed
            # past this point, and the message says why.
            self.report({"ERROR"}, f"footfall: {e}")
            return {"CANCELLED"}
        except (KeyError, ValueError) as e:
            self.report({"ERROR"}, f"footfall: {e}")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report(
            {"INFO"},
            f"footfall: {report.frames} frames, {report.keyed_bones} keys, "
            f"{report.planted} planted feet on level '{level.level_id}' "
            f"({level.triangle_count} triangles)",
        )
        return {"FINISHED"}


class FOOTFALL_PT_panel(bpy.types.Panel):
    bl_label = "footfall"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "footfall"

    def draw(self, context):
        layout = self.layout
        s = context.scene.footfall
        col = layout.column()
        col.prop(s, "server")
        col.prop(s, "auth_token")
        col.prop(s, "tls_root_certs_file")
        col.prop(s, "level_id")
        col.prop(s, "ground")
        col.prop(s, "armature")
        if s.armature is not None:
            bones = s.armature.data
            col.prop_search(s, "hips_bone", bones, "bones")
            col.prop_search(s, "root_bone", bones, "bones")
            for i, leg in enumerate(s.legs):
                box = layout.box()
                row = box.row()
                row.label(text=f"Leg {i + 1}")
                row.operator("footfall.remove_leg", text="", icon="X").index = i
                box.prop_search(leg, "foot_bone", bones, "bones")
                box.prop_search(leg, "toe_bone", bones, "bones")
                box.prop_search(leg, "ik_target_bone", bones, "bones")
                box.prop(leg, "contact_property")
            layout.operator("footfall.add_leg", icon="ADD")
        col = layout.column()
        col.prop(s, "algorithm")
        col.prop(s, "foot_height_m")
        col.prop(s, "toe_height_m")
        col.prop(s, "smoothing_hz")
        col.prop(s, "foot_lock")
        col.prop(s, "pelvis")
        col.prop(s, "keep_original_action")
        layout.operator("footfall.bake_foot_placement", icon="ANIM")


_classes = (
    FootfallLeg,
    FootfallSettings,
    FOOTFALL_OT_add_leg,
    FOOTFALL_OT_remove_leg,
    FOOTFALL_OT_bake_foot_placement,
    FOOTFALL_PT_panel,
)


def register() -> None:
    for cls in _classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.footfall = PointerProperty(type=FootfallSettings)


def unregister() -> None:
    del bpy.types.Scene.footfall
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
