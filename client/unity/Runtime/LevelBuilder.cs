// LevelBuilder: collision geometry gathered per footfall layer (0..31) and uploaded as one level,
// one mesh per layer. Not UnityEngine-dependent: FootfallLevel (the MonoBehaviour) feeds it a
// scene's colliders in world space (MeshCollider triangles, BoxCollider corners, TerrainCollider
// heights); this is what is tested under mono.
// Positions are world, in the frame given to Upload (Unity: meters, +Y up, left-handed).
using System;

namespace Footfall
{
    public sealed class LevelBuilder
    {
        public const int LayerCount = 32;
        readonly LevelMesh[] layers_ = new LevelMesh[LayerCount];

        /// <summary>Maps an engine layer (Unity: 0..31) to a footfall layer: identity by
        /// default; -1 leaves that engine layer out of the level.</summary>
        public readonly int[] LayerMap = new int[LayerCount];

        public LevelBuilder()
        {
            for (int i = 0; i < LayerCount; ++i) LayerMap[i] = i;
        }

        /// <summary>Footfall layer of engine layer `engineLayer`, or -1 when it is left out.</summary>
        public int MapLayer(int engineLayer)
        {
            if (engineLayer < 0 || engineLayer >= LayerCount) return -1;
            int mapped = LayerMap[engineLayer];
            return mapped >= 0 && mapped < LayerCount ? mapped : -1;
        }

        /// <summary>The footfall layer mask of an engine layer mask (Unity: LayerMask.value), for
        /// SolverSettings.IkLayerMask / BodyLayerMask.</summary>
        public uint MapMask(int engineMask)
        {
            uint mask = 0;
            for (int i = 0; i < LayerCount; ++i)
            {
                if ((engineMask & (1 << i)) == 0) continue;
                int mapped = MapLayer(i);
                if (mapped >= 0) mask |= 1u << mapped;
            }
            return mask;
        }

        public void Clear()
        {
            foreach (LevelMesh m in layers_)
            {
                if (m == null) continue;
                m.PositionFloatCount = 0;
                m.IndexCount = 0;
            }
        }

        public int TriangleCount
        {
            get
            {
                int n = 0;
                foreach (LevelMesh m in layers_) if (m != null) n += m.IndexCount / 3;
                return n;
            }
        }

        LevelMesh Mesh(int layer, int addFloats, int addIndices)
        {
            LevelMesh m = layers_[layer];
            if (m == null) m = layers_[layer] = new LevelMesh { Name = "layer" + layer, Layer = (uint)layer };
            if (m.PositionFloatCount + addFloats > m.Positions.Length)
                Array.Resize(ref m.Positions, Math.Max(m.PositionFloatCount + addFloats, 2 * m.Positions.Length));
            if (m.IndexCount + addIndices > m.Indices.Length)
                Array.Resize(ref m.Indices, Math.Max(m.IndexCount + addIndices, 2 * m.Indices.Length));
            return m;
        }

        /// <summary>Triangles on engine layer `engineLayer`: `vertices` world positions, three
        /// `triangles` indices per triangle (Unity: Mesh.vertices through localToWorldMatrix,
        /// Mesh.triangles). Returns false when the layer is left out.</summary>
        public bool AddTriangles(int engineLayer, Vec3[] vertices, int vertexCount, int[] triangles, int indexCount)
        {
            int layer = MapLayer(engineLayer);
            if (layer < 0) return false;
            if (indexCount % 3 != 0) throw new ArgumentException("indexCount must be a multiple of 3");
            LevelMesh m = Mesh(layer, 3 * vertexCount, indexCount);
            uint first = (uint)(m.PositionFloatCount / 3);
            for (int i = 0; i < vertexCount; ++i)
            {
                m.Positions[m.PositionFloatCount++] = vertices[i].x;
                m.Positions[m.PositionFloatCount++] = vertices[i].y;
                m.Positions[m.PositionFloatCount++] = vertices[i].z;
            }
            for (int i = 0; i < indexCount; ++i)
            {
                int v = triangles[i];
                if (v < 0 || v >= vertexCount)
                    throw new ArgumentException("triangles[" + i + "] is " + v + ", beyond " + vertexCount + " vertices");
                m.Indices[m.IndexCount++] = first + (uint)v;
            }
            return true;
        }

        // Corner i of a box: bit 0 = +x, bit 1 = +y, bit 2 = +z. Two triangles per face.
        static readonly int[] BoxTriangles =
        {
            0, 2, 3, 0, 3, 1, // -z
            4, 5, 7, 4, 7, 6, // +z
            0, 4, 6, 0, 6, 2, // -x
            1, 3, 7, 1, 7, 5, // +x
            0, 1, 5, 0, 5, 4, // -y
            2, 6, 7, 2, 7, 3, // +y
        };

        /// <summary>A box from its 8 world corners, corner i at (bit 0: +x, bit 1: +y, bit 2: +z)
        /// of the box's own axes (Unity: transform.TransformPoint(center + Scale(size / 2, signs))).</summary>
        public bool AddBox(int engineLayer, Vec3[] corners)
        {
            if (corners.Length < 8) throw new ArgumentException("a box has 8 corners");
            return AddTriangles(engineLayer, corners, 8, BoxTriangles, BoxTriangles.Length);
        }

        /// <summary>A height field (Unity: TerrainCollider): heights[z * resolutionX + x] in meters
        /// above `origin` (TerrainData.GetHeights times size.y), samples spread evenly over
        /// sizeX by sizeZ meters; every `step`-th sample is used (1 = all).</summary>
        public bool AddHeightfield(int engineLayer, Vec3 origin, float sizeX, float sizeZ, float[] heights,
                                   int resolutionX, int resolutionZ, int step = 1)
        {
            if (resolutionX < 2 || resolutionZ < 2 || heights.Length < resolutionX * resolutionZ)
                throw new ArgumentException("a height field needs at least 2 x 2 samples");
            if (step < 1) step = 1;
            int nx = (resolutionX - 1) / step + 1, nz = (resolutionZ - 1) / step + 1;
            var vertices = new Vec3[nx * nz];
            for (int z = 0; z < nz; ++z)
            {
                for (int x = 0; x < nx; ++x)
                {
                    int sx = Math.Min(x * step, resolutionX - 1), sz = Math.Min(z * step, resolutionZ - 1);
                    vertices[z * nx + x] = new Vec3(origin.x + sizeX * sx / (resolutionX - 1),
                                                    origin.y + heights[sz * resolutionX + sx],
                                                    origin.z + sizeZ * sz / (resolutionZ - 1));
                }
            }
            var triangles = new int[6 * (nx - 1) * (nz - 1)];
            int t = 0;
            for (int z = 0; z + 1 < nz; ++z)
            {
                for (int x = 0; x + 1 < nx; ++x)
                {
                    int a = z * nx + x, b = a + 1, c = a + nx, d = c + 1;
                    triangles[t++] = a; triangles[t++] = c; triangles[t++] = b;
                    triangles[t++] = b; triangles[t++] = c; triangles[t++] = d;
                }
            }
            return AddTriangles(engineLayer, vertices, vertices.Length, triangles, triangles.Length);
        }

        /// <summary>Uploads every non-empty layer as one mesh of level `levelId` (replacing a
        /// level of that id). Throws FootfallException (InvalidArgument when empty).</summary>
        public LevelInfo Upload(FootfallClient client, string levelId, EngineFrame frame)
        {
            var meshes = new LevelMesh[LayerCount];
            int count = 0;
            foreach (LevelMesh m in layers_) if (m != null && m.IndexCount > 0) meshes[count++] = m;
            if (count == 0) throw new FootfallException(Status.InvalidArgument, "the level " + levelId + " has no triangles");
            return client.UploadMeshes(levelId, frame, meshes, count);
        }
    }
}
