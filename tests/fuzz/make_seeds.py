#!/usr/bin/env python3
"""Writes the generated seeds of tests/fuzz/corpus/<target>/ (small inputs in the shapes the
tests use). Protobuf seeds are text format encoded with `protoc --encode`; upload and pose_frame
inputs are records: a 2-byte little-endian length, then the message (fuzz_checks.h SplitRecords).
Run from the repository root: tests/fuzz/make_seeds.py"""
import base64
import json
import os
import struct
import subprocess

ROOT = os.path.dirname(os.path.abspath(__file__))
PROTO = os.path.join(ROOT, "..", "..", "proto")
CORPUS = os.path.join(ROOT, "corpus")


def write(target, name, data):
    os.makedirs(os.path.join(CORPUS, target), exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(CORPUS, target, name), "wb") as f:
        f.write(data)


def encode(message, text):
    return subprocess.run(
        ["protoc", "--proto_path=" + PROTO, "--encode=footfall.v1." + message,
         "footfall/v1/level.proto", "footfall/v1/placement.proto"],
        input=text.encode(), capture_output=True, check=True).stdout


def records(*messages):
    return b"".join(struct.pack("<H", len(m)) + m for m in messages)


# --- OBJ: the forms obj_loader_test.cc covers.
square = "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\n"
write("obj", "quad.obj", square + "f 1 2 3 4\n")
write("obj", "forms.obj", square + "f 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf 1/1/1 2/2/1 3/3/1\n"
      "f -4/-3/-1 -3/-2/-1 -2/-1/-1\n")
write("obj", "groups.obj", "o floor\n" + square + "g a b\nusemtl stone\nf 1 2 3\ng named\n"
      "f 1 3 4\n")
write("obj", "negative.obj", square + "f -4 -3 -2\nv 5 5 5\nf -1 -2 -3\n")
write("obj", "continued.obj", square + "f 1 2 \\\r\n  3 4\n# comment\nvt 0 1\nvn 0 1 0\n")
write("obj", "numbers.obj", "v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv +1 0 1e-50\nf 1 2 3\n")
write("obj", "bad_index.obj", square + "f 1 2 9\n")
write("obj", "nan.obj", "v nan 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n")

# --- glTF: the first byte is the extension (bit 0: .glb), then the file.
positions = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 0, 1)
indices = struct.pack("<3H", 0, 1, 2) + b"\0\0"
buffer = positions + indices


def gltf_doc(uri=None, extra_node=None):
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "floor", "translation": [1, 0, 0],
                   "rotation": [0, 0, 0, 1], "scale": [1, 1, -1], "children": [1]},
                  extra_node or {"mesh": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0,
                                                       0, 2, 0, 1]}],
        "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0},
                                                   "indices": 1, "material": 0, "mode": 4}]}],
        "materials": [{"name": "stone"}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 0, 1]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
        "buffers": [{"byteLength": len(buffer)}],
    }
    if uri is not None:
        doc["buffers"][0]["uri"] = uri
    return doc


def glb(doc, binary):
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text
    body += struct.pack("<II", len(binary), 0x004E4942) + binary
    return b"glTF" + struct.pack("<II", 2, 12 + len(body)) + body


data_uri = "data:application/octet-stream;base64," + base64.b64encode(buffer).decode()
write("gltf", "embedded.gltf", b"\0" + json.dumps(gltf_doc(data_uri)).encode())
write("gltf", "external.gltf", b"\0" + json.dumps(gltf_doc("level.bin")).encode())
write("gltf", "triangle.glb", b"\1" + glb(gltf_doc(), buffer))
strip = gltf_doc(data_uri)
strip["meshes"][0]["primitives"][0]["mode"] = 5
strip["meshes"][0]["primitives"].append({"attributes": {"POSITION": 0}, "mode": 6})
write("gltf", "strip_fan.gltf", b"\0" + json.dumps(strip).encode())
sparse = gltf_doc(data_uri)
sparse["accessors"][0]["sparse"] = {
    "count": 1, "indices": {"bufferView": 1, "componentType": 5123},
    "values": {"bufferView": 0}}
sparse.pop("scene")
write("gltf", "sparse_noscene.gltf", b"\0" + json.dumps(sparse).encode())

# --- upload: a header record, then mesh chunks.
header = encode("UploadLevelChunk", 'header { level_id: "fuzz" expected_triangle_count: 3 '
                'layer_rules { pattern: "wall*" layer: 3 } }')
header_any = encode("UploadLevelChunk", 'header { level_id: "fuzz" }')
quad = encode("UploadLevelChunk", 'mesh { name: "floor" positions: [0, 0, 0, 1, 0, 0, 1, 0, 1, '
              '0, 0, 1] indices: [0, 1, 2, 0, 2, 3] }')
wall = encode("UploadLevelChunk", 'mesh { name: "wall_a" layer: 2 positions: [0, 0, 0, 0, 1, 0, '
              '0, 1, 1] indices: [0, 1, 2] }')
write("upload", "two_chunks", records(header, quad, wall))
write("upload", "no_count", records(header_any, wall))
write("upload", "bad_index", records(header_any, encode(
    "UploadLevelChunk", "mesh { positions: [0, 0, 0, 1, 0, 0, 0, 0, 1] indices: [0, 1, 9] }")))

# --- pose_frame: a few frames of one stream, nested and packed.
foot = ('ankle_position {{ x: {x} y: 0.1 z: {z} }} ankle_rotation {{ w: 1 }} '
        'toe_position {{ x: {x} y: 0.02 z: {tz} }} {extra}')
def nested(frame_id, t, x, extra="", settings=""):
    return encode("PoseFrame", (
        'level_id: "demo" frame_id: {f} time_s: {t} {s} characters {{ character_id: 7 '
        'root_position {{ x: {x} y: 0 z: 0 }} root_rotation {{ w: 1 }} '
        'root_velocity {{ x: 1.2 }} feet {{ {l} }} feet {{ {r} }} }}').format(
            f=frame_id, t=t, x=x, s=settings,
            l=foot.format(x=x, z=-0.1, tz=0.05, extra=extra),
            r=foot.format(x=x + 0.3, z=0.1, tz=0.25, extra=extra)))

walk = [nested(i, i / 60.0, i * 0.02) for i in range(4)]
write("pose_frame", "nested_walk", records(*walk))
write("pose_frame", "nested_hips", records(*[nested(
    i, i / 60.0, 6 + i * 0.02,
    "contact_weight: 1 hip_position { x: 6 y: 0.9 z: 0 } leg_length_m: 0.85") for i in range(3)]))
write("pose_frame", "time_jump", records(nested(0, 1.0, 0), nested(1, 1e300, 0.02),
                                         nested(2, -5, 0.04)))
write("pose_frame", "settings", records(nested(
    0, 0, 24, settings="settings { foot_lock: true pelvis: true smoothing_hz: 12 ik_layer_mask: 3 body_layer_mask: 5 }"),
    nested(1, 0.016, 24.02)))
packed = encode("PoseFrame", (
    'level_id: "demo" frame_id: 1 time_s: 0.5 packed { character_ids: [1, 2] feet_counts: [2, 1] '
    'roots: [0, 0, 0, 0, 0, 0, 1, 1, 0, 0,  5, 0, 18, 0, 0, 0, 1, 0, 0, 0] '
    'feet: [0, 0.1, -0.1, 0, 0, 0, 1, 0.1, 0.02, 0.1, nan, '
    '0.3, 0.1, 0.1, 0, 0, 0, 1, 0.4, 0.02, 0.1, 1, '
    '5, 0.1, 18, 0, 0, 0, 1, nan, 0, 0, 0.5] '
    'hip_positions: [0, 0.9, -0.1, 0.3, 0.9, 0.1, nan, 0, 0] leg_lengths_m: [0.8, nan, 0.8] }'))
write("pose_frame", "packed", records(packed, packed))
