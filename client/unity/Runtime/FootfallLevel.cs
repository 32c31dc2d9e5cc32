// FootfallLevel: uploads the colliders under this GameObject (or the whole scene) to the
// footfall server as one level, each GameObject's Unity layer mapped to a footfall layer, so
// that the seed's fake stairs (steps on one layer, a ramp on another) work from Unity layers.
// MeshCollider: its sharedMesh in world space; BoxCollider: its 12 triangles; TerrainCollider:
// the terrain's heights (every `terrainStep`-th sample). Thin over LevelBuilder (tested under
// mono). Uploads in Start, and again when the server comes back after being away (a restarted
// server has no levels), checked every `retrySeconds`; the upload runs on the main thread and
// blocks it up to the client's level timeout, so keep levels to what the feet need.
using System.Collections.Generic;
using UnityEngine;

namespace Footfall.Unity
{
    [AddComponentMenu("Footfall/Footfall Level")]
    public class FootfallLevel : MonoBehaviour
    {
        [System.Serializable]
        public struct LayerMapping
        {
            [Tooltip("Unity layer (0..31)")] public int unityLayer;
            [Tooltip("footfall layer (0..31), or -1 to leave this Unity layer out")] public int footfallLayer;
        }

        public string serverAddress = "127.0.0.1:50051";
        public string levelId = "unity";
        [Tooltip("Only the colliders under this object; off: every collider of the scene")]
        public bool childrenOnly = true;
        [Tooltip("Unity layers whose colliders are uploaded")]
        public LayerMask includeLayers = ~0;
        [Tooltip("Unity layer -> footfall layer; layers not listed map to the same number")]
        public List<LayerMapping> layerMap = new List<LayerMapping>();
        [Tooltip("Use every n-th terrain height sample")]
        [Min(1)] public int terrainStep = 2;
        [Tooltip("Seconds between checks that the server still has the level")]
        public float retrySeconds = 2f;

        public LevelInfo Info { get; private set; }
        public bool Uploaded { get; private set; }

        FootfallClient client_;
        float nextCheck_;

        /// <summary>The footfall mask of a Unity layer mask under this level's mapping.</summary>
        public uint MapMask(int unityMask) { return Builder().MapMask(unityMask); }

        LevelBuilder Builder()
        {
            var builder = new LevelBuilder();
            foreach (LayerMapping m in layerMap)
            {
                if (m.unityLayer >= 0 && m.unityLayer < LevelBuilder.LayerCount) builder.LayerMap[m.unityLayer] = m.footfallLayer;
            }
            for (int i = 0; i < LevelBuilder.LayerCount; ++i)
            {
                if ((includeLayers.value & (1 << i)) == 0) builder.LayerMap[i] = -1;
            }
            return builder;
        }

        /// <summary>The scene's colliders as a LevelBuilder (world space, Unity frame).</summary>
        public LevelBuilder Collect()
        {
            LevelBuilder builder = Builder();
            Collider[] colliders = childrenOnly ? GetComponentsInChildren<Collider>()
                                                : FindObjectsOfType<Collider>();
            foreach (Collider c in colliders)
            {
                if (!c.enabled || c.isTrigger) continue;
                int layer = c.gameObject.layer;
                var mesh = c as MeshCollider;
                var box = c as BoxCollider;
                var terrain = c as TerrainCollider;
                if (mesh != null && mesh.sharedMesh != null) AddMesh(builder, layer, mesh);
                else if (box != null) AddBox(builder, layer, box);
                else if (terrain != null && terrain.terrainData != null) AddTerrain(builder, layer, terrain);
            }
            return builder;
        }

        static void AddMesh(LevelBuilder builder, int layer, MeshCollider collider)
        {
            Mesh mesh = collider.sharedMesh;
            Vector3[] local = mesh.vertices;
            int[] triangles = mesh.triangles;
            Matrix4x4 world = collider.transform.localToWorldMatrix;
            var vertices = new Vec3[local.Length];
            for (int i = 0; i < local.Length; ++i)
            {
                Vector3 p = world.MultiplyPoint3x4(local[i]);
                vertices[i] = new Vec3(p.x, p.y, p.z);
            }
            builder.AddTriangles(layer, vertices, vertices.Length, triangles, triangles.Length);
        }

        static void AddBox(LevelBuilder builder, int layer, BoxCollider box)
        {
            var corners = new Vec3[8];
            Vector3 half = box.size * 0.5f;
            for (int i = 0; i < 8; ++i)
            {
                var local = new Vector3((i & 1) != 0 ? half.x : -half.x, (i & 2) != 0 ? half.y : -half.y,
                                        (i & 4) != 0 ? half.z : -half.z);
                Vector3 p = box.transform.TransformPoint(box.center + local);
                corners[i] = new Vec3(p.x, p.y, p.z);
            }
            builder.AddBox(layer, corners);
        }

        void AddTerrain(LevelBuilder builder, int layer, TerrainCollider collider)
        {
            TerrainData data = collider.terrainData;
            int resolution = data.heightmapResolution;
            float[,] normalized = data.GetHeights(0, 0, resolution, resolution); // [z, x], 0..1
            var heights = new float[resolution * resolution];
            for (int z = 0; z < resolution; ++z)
                for (int x = 0; x < resolution; ++x) heights[z * resolution + x] = normalized[z, x] * data.size.y;
            Vector3 origin = collider.transform.position;
            builder.AddHeightfield(layer, new Vec3(origin.x, origin.y, origin.z), data.size.x, data.size.z, heights,
                                   resolution, resolution, terrainStep);
        }

        /// <summary>Collects and uploads now. Throws FootfallException.</summary>
        public LevelInfo Upload()
        {
            if (client_ == null)
            {
                ClientOptions options = ClientOptions.Defaults();
                options.require_connection = 0; // a missing server is an error of the upload, not of connecting
                options.connect_timeout_ms = 0;
                options.call_timeout_ms = 500; // the periodic ListLevels check on the main thread
                client_ = FootfallClient.Connect(serverAddress, options);
            }
            Info = Collect().Upload(client_, levelId, EngineFrame.Unity);
            Uploaded = true;
            return Info;
        }

        void Start() { TryUpload(); }

        void Update()
        {
            if (Time.unscaledTime < nextCheck_) return;
            nextCheck_ = Time.unscaledTime + retrySeconds;
            if (!Uploaded) { TryUpload(); return; }
            // A restarted server has no levels: upload again when ours is gone.
            try
            {
                bool present = false;
                foreach (LevelInfo l in client_.ListLevels()) present |= l.LevelId == levelId;
                if (!present) TryUpload();
            }
            catch (FootfallException) { Uploaded = false; } // away: retried on the next check
        }

        void TryUpload()
        {
            try
            {
                LevelInfo info = Upload();
                Debug.Log("footfall: level " + levelId + " uploaded, " + info.triangle_count + " triangles", this);
            }
            catch (FootfallException e)
            {
                Uploaded = false;
                Debug.LogWarning("footfall: level " + levelId + " not uploaded (" + e.Message + "); retrying", this);
            }
        }

        void OnDestroy()
        {
            if (client_ != null) client_.Dispose();
            client_ = null;
        }
    }
}
