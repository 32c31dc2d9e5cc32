// P/Invoke declarations of client/include/footfall/footfall.h (ABI 2), field for field.
// Every struct is blittable ([StructLayout(Sequential)], ints, floats, pointers and a fixed
// buffer only), so arrays of them are pinned, never copied or allocated, on the per-frame calls.
// Nothing here touches UnityEngine: it is compiled with mono-mcs and tested under mono in ctest.
//
// The native library is libfootfall_client (footfall_client.dll, libfootfall_client.so,
// libfootfall_client.dylib), built by the footfall CMake project; in Unity put it under
// Assets/Plugins (or the package's Plugins folder) for each platform.
using System;
using System.Runtime.InteropServices;

namespace Footfall
{
    /// <summary>The gRPC status codes, by value (ff_status).</summary>
    public enum Status : int
    {
        Ok = 0,
        Cancelled = 1,
        Unknown = 2,
        InvalidArgument = 3,
        DeadlineExceeded = 4,
        NotFound = 5,
        AlreadyExists = 6,
        PermissionDenied = 7,
        ResourceExhausted = 8,
        FailedPrecondition = 9,
        Aborted = 10,
        OutOfRange = 11,
        Unimplemented = 12,
        Internal = 13,
        Unavailable = 14,
        DataLoss = 15,
        Unauthenticated = 16,
    }

    /// <summary>ff_engine_frame: the frame of positions and rotations in and out.</summary>
    public enum EngineFrame : int
    {
        Canonical = 0, // glTF, Godot: right-handed, +Y up, meters
        Unity = 1,     // left-handed, +Y up, +Z forward, meters
        Unreal = 2,    // left-handed, +Z up, +X forward, centimeters
    }

    /// <summary>ff_solver_settings.algorithm.</summary>
    public enum Algorithm : int
    {
        Unspecified = 0, // the server's default (toes when a toe position is given)
        Ankle = 1,       // one ray under the ankle (seed III-B)
        Toes = 2,        // ray under the toe base, ankle rebuilt from it (seed III-C)
    }

    /// <summary>ff_vec3: a position or direction in the call's frame and length unit.</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct Vec3
    {
        public float x, y, z;
        public Vec3(float x, float y, float z) { this.x = x; this.y = y; this.z = z; }
        public override string ToString() { return "(" + x + ", " + y + ", " + z + ")"; }
    }

    /// <summary>ff_quat: unit, Hamilton; identity (0, 0, 0, 1).</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct Quat
    {
        public float x, y, z, w;
        public Quat(float x, float y, float z, float w) { this.x = x; this.y = y; this.z = z; this.w = w; }
        public static readonly Quat Identity = new Quat(0, 0, 0, 1);
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct ClientOptions
    {
        public int connect_timeout_ms; // wait this long for the server; 0 = do not wait. 2000
        public int require_connection; // fail with Unavailable when not reachable. 1
        public int call_timeout_ms;    // list, unload, raycast. 5000
        public int level_timeout_ms;   // load, upload. 60000
        public int reconnect_min_ms;   // 100
        public int reconnect_max_ms;   // 2000

        public static ClientOptions Defaults()
        {
            ClientOptions o;
            Native.ff_client_options_init(out o);
            return o;
        }
    }

    /// <summary>ff_client_security: pointers to NUL-terminated PEM text / token (IntPtr.Zero =
    /// not given). FootfallClient.Connect fills it from strings.</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct ClientSecurityNative
    {
        public int tls;
        public IntPtr tls_root_certs_pem;
        public IntPtr tls_client_cert_pem;
        public IntPtr tls_client_key_pem;
        public IntPtr tls_server_name;
        public IntPtr auth_token;
    }

    [StructLayout(LayoutKind.Sequential)]
    public unsafe struct LevelInfo
    {
        public fixed byte level_id[128]; // NUL-terminated UTF-8
        public ulong version;
        public ulong triangle_count;
        public ulong vertex_count;
        public Vec3 bounds_min; // canonical, meters
        public Vec3 bounds_max;
        public ulong memory_bytes;
        public double build_ms;

        public string LevelId
        {
            get
            {
                fixed (byte* p = level_id) { return Native.Utf8(new IntPtr(p)); }
            }
        }
    }

    /// <summary>ff_mesh (ABI 2).</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct MeshNative
    {
        public IntPtr name;
        public IntPtr positions;
        public UIntPtr position_float_count;
        public IntPtr indices;
        public UIntPtr index_count;
        public uint layer;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct Ray
    {
        public Vec3 origin;       // world, in the call's frame
        public Vec3 direction;    // any non-zero length
        public float max_distance; // frame's length unit; 0 = 1000 m
        public uint layer_mask;   // bit i = layer i; 0xFFFFFFFF = all
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct RayHit
    {
        public int hit;
        public float distance; // frame's length unit
        public Vec3 point;
        public Vec3 normal;
        public uint layer;
        public uint triangle_index;
    }

    /// <summary>ff_solver_settings: every setting of the solver. Each property setter also sets
    /// its FF_SET_* bit, so only what was set is sent (the rest keeps the level below: server
    /// defaults &lt; the stream's sticky settings &lt; a character's override). Meters, seconds,
    /// degrees and hertz in every engine frame, never converted. Ranges: see footfall.h.</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct SolverSettings
    {
        public uint set_fields;
        public int algorithm;
        public float foot_height_m;
        public float toe_height_m;
        public float ray_start_above_m;
        public float ray_length_below_m;
        public uint ik_layer_mask;
        public int foot_lock;
        public uint body_layer_mask;
        public uint probe_count;
        public float max_foot_angle_deg;
        public float smoothing_hz;
        public float lock_release_distance_m;
        public int pelvis;
        public float pelvis_max_offset_m;
        public int plant_prediction;
        public float leg_length_m;
        public float probe_heel_offset_m;
        public float probe_ball_offset_m;
        public float probe_side_offset_m;
        public float lock_blend_time_s;
        public float pelvis_max_speed_mps;
        public float step_min_height_m;
        public float step_max_height_m;
        public float contact_height_m;
        public float contact_release_height_m;
        public float contact_speed_mps;
        public float contact_release_speed_mps;
        public float capsule_radius_m;
        public float step_look_ahead_s;
        public float planted_max_speed_mps;

        // FF_SET_* bits.
        public const uint SetAlgorithm = 1u << 0;
        public const uint SetFootHeight = 1u << 1;
        public const uint SetToeHeight = 1u << 2;
        public const uint SetRayStartAbove = 1u << 3;
        public const uint SetRayLengthBelow = 1u << 4;
        public const uint SetIkLayerMask = 1u << 5;
        public const uint SetFootLock = 1u << 6;
        public const uint SetBodyLayerMask = 1u << 7;
        public const uint SetProbeCount = 1u << 8;
        public const uint SetMaxFootAngle = 1u << 9;
        public const uint SetSmoothing = 1u << 10;
        public const uint SetLockReleaseDistance = 1u << 11;
        public const uint SetPelvis = 1u << 12;
        public const uint SetPelvisMaxOffset = 1u << 13;
        public const uint SetPlantPrediction = 1u << 14;
        public const uint SetLegLength = 1u << 15;
        public const uint SetProbeHeelOffset = 1u << 16;
        public const uint SetProbeBallOffset = 1u << 17;
        public const uint SetProbeSideOffset = 1u << 18;
        public const uint SetLockBlendTime = 1u << 19;
        public const uint SetPelvisMaxSpeed = 1u << 20;
        public const uint SetStepMinHeight = 1u << 21;
        public const uint SetStepMaxHeight = 1u << 22;
        public const uint SetContactHeight = 1u << 23;
        public const uint SetContactReleaseHeight = 1u << 24;
        public const uint SetContactSpeed = 1u << 25;
        public const uint SetContactReleaseSpeed = 1u << 26;
        public const uint SetCapsuleRadius = 1u << 27;
        public const uint SetStepLookAhead = 1u << 28;
        public const uint SetPlantedMaxSpeed = 1u << 29;
        public const uint SetAll = (1u << 30) - 1u;

        public bool IsSet(uint bit) { return (set_fields & bit) != 0; }

        public Algorithm Algorithm { get { return (Algorithm)algorithm; } set { algorithm = (int)value; set_fields |= SetAlgorithm; } }
        /// <summary>Ankle joint above the sole, meters [0, 0.5].</summary>
        public float FootHeightM { get { return foot_height_m; } set { foot_height_m = value; set_fields |= SetFootHeight; } }
        /// <summary>Toe-base joint above the sole, meters [0, 0.5].</summary>
        public float ToeHeightM { get { return toe_height_m; } set { toe_height_m = value; set_fields |= SetToeHeight; } }
        public float RayStartAboveM { get { return ray_start_above_m; } set { ray_start_above_m = value; set_fields |= SetRayStartAbove; } }
        public float RayLengthBelowM { get { return ray_length_below_m; } set { ray_length_below_m = value; set_fields |= SetRayLengthBelow; } }
        /// <summary>Layers the foot rays see (bit i = footfall layer i).</summary>
        public uint IkLayerMask { get { return ik_layer_mask; } set { ik_layer_mask = value; set_fields |= SetIkLayerMask; } }
        public bool FootLock { get { return foot_lock != 0; } set { foot_lock = value ? 1 : 0; set_fields |= SetFootLock; } }
        /// <summary>Layers the root / body probe sees (fake stairs: the ramp).</summary>
        public uint BodyLayerMask { get { return body_layer_mask; } set { body_layer_mask = value; set_fields |= SetBodyLayerMask; } }
        /// <summary>Rays per foot: 1, 3 or 5.</summary>
        public uint ProbeCount { get { return probe_count; } set { probe_count = value; set_fields |= SetProbeCount; } }
        public float MaxFootAngleDeg { get { return max_foot_angle_deg; } set { max_foot_angle_deg = value; set_fields |= SetMaxFootAngle; } }
        public float SmoothingHz { get { return smoothing_hz; } set { smoothing_hz = value; set_fields |= SetSmoothing; } }
        public float LockReleaseDistanceM { get { return lock_release_distance_m; } set { lock_release_distance_m = value; set_fields |= SetLockReleaseDistance; } }
        public bool Pelvis { get { return pelvis != 0; } set { pelvis = value ? 1 : 0; set_fields |= SetPelvis; } }
        public float PelvisMaxOffsetM { get { return pelvis_max_offset_m; } set { pelvis_max_offset_m = value; set_fields |= SetPelvisMaxOffset; } }
        public bool PlantPrediction { get { return plant_prediction != 0; } set { plant_prediction = value ? 1 : 0; set_fields |= SetPlantPrediction; } }
        public float LegLengthM { get { return leg_length_m; } set { leg_length_m = value; set_fields |= SetLegLength; } }
        public float ProbeHeelOffsetM { get { return probe_heel_offset_m; } set { probe_heel_offset_m = value; set_fields |= SetProbeHeelOffset; } }
        public float ProbeBallOffsetM { get { return probe_ball_offset_m; } set { probe_ball_offset_m = value; set_fields |= SetProbeBallOffset; } }
        public float ProbeSideOffsetM { get { return probe_side_offset_m; } set { probe_side_offset_m = value; set_fields |= SetProbeSideOffset; } }
        public float LockBlendTimeS { get { return lock_blend_time_s; } set { lock_blend_time_s = value; set_fields |= SetLockBlendTime; } }
        public float PelvisMaxSpeedMps { get { return pelvis_max_speed_mps; } set { pelvis_max_speed_mps = value; set_fields |= SetPelvisMaxSpeed; } }
        public float StepMinHeightM { get { return step_min_height_m; } set { step_min_height_m = value; set_fields |= SetStepMinHeight; } }
        public float StepMaxHeightM { get { return step_max_height_m; } set { step_max_height_m = value; set_fields |= SetStepMaxHeight; } }
        public float ContactHeightM { get { return contact_height_m; } set { contact_height_m = value; set_fields |= SetContactHeight; } }
        public float ContactReleaseHeightM { get { return contact_release_height_m; } set { contact_release_height_m = value; set_fields |= SetContactReleaseHeight; } }
        public float ContactSpeedMps { get { return contact_speed_mps; } set { contact_speed_mps = value; set_fields |= SetContactSpeed; } }
        public float ContactReleaseSpeedMps { get { return contact_release_speed_mps; } set { contact_release_speed_mps = value; set_fields |= SetContactReleaseSpeed; } }
        public float CapsuleRadiusM { get { return capsule_radius_m; } set { capsule_radius_m = value; set_fields |= SetCapsuleRadius; } }
        public float StepLookAheadS { get { return step_look_ahead_s; } set { step_look_ahead_s = value; set_fields |= SetStepLookAhead; } }
        public float PlantedMaxSpeedMps { get { return planted_max_speed_mps; } set { planted_max_speed_mps = value; set_fields |= SetPlantedMaxSpeed; } }
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct SessionOptionsNative
    {
        public IntPtr level_id;
        public EngineFrame frame;
        public IntPtr settings; // const ff_solver_settings*
        public uint packed_min_characters;
        public int fade_time_ms;
        public int stale_after_ms;
        public int reconnect_min_ms;
        public int reconnect_max_ms;
        public int stall_timeout_ms;
    }

    /// <summary>ff_foot_pose: one animated foot (Unity: GetIKPosition/GetIKRotation).</summary>
    [StructLayout(LayoutKind.Sequential)]
    public struct FootPose
    {
        public Vec3 ankle_position;
        public Quat ankle_rotation;
        public Vec3 toe_position; // read only when has_toe_position
        public int has_toe_position;
        public float contact_weight; // 0..1, read only when has_contact_weight
        public int has_contact_weight;
        public Vec3 hip_position; // read only when has_hip_position
        public int has_hip_position;
        public float leg_length_m; // meters in every frame; read only when has_leg_length
        public int has_leg_length;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct CharacterPose
    {
        public ulong character_id;
        public Vec3 root_position;
        public Quat root_rotation;
        public Vec3 root_velocity; // length unit per second
        public uint foot_count;
        public IntPtr settings; // const ff_solver_settings*: override; IntPtr.Zero = none
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct FrameHeader
    {
        public IntPtr level_id; // IntPtr.Zero: the session's level
        public ulong frame_id;  // 0 = previous + 1
        public double time_s;
        public IntPtr settings; // sticky from this frame on; IntPtr.Zero = none
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct FootCorrection
    {
        public Vec3 ik_position;
        public Quat ik_rotation;
        public float position_weight; // 0..1, faded while the server is away
        public float rotation_weight;
        public int grounded;
        public int locked;
        public Vec3 ground_point;
        public Vec3 ground_normal;
        public uint ground_layer;
        public float contact_weight;
        public int plant_predicted;
        public Vec3 plant_point;
        public float plant_time_s;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct CharacterCorrection
    {
        public ulong character_id;
        public Vec3 pelvis_offset; // faded while the server is away
        public uint first_foot;    // index of its first foot in the session's foot array
        public uint foot_count;    // 0 when has_error
        public int has_error;      // message: FootfallSession.CharacterError
        public int grounded;       // body probe
        public float ground_height;
        public float slope_deg;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct CorrectionInfo
    {
        public int available; // 0: no answer yet; use the animation as it is
        public ulong frame_id;
        public ulong level_version;
        public double age_s;
        public float weight_scale; // 1 while live, fading to 0 while the server is away
        public int connected;
        public UIntPtr character_count;
        public UIntPtr foot_count;
        public Status frame_error;
    }

    [StructLayout(LayoutKind.Sequential)]
    public struct SessionStats
    {
        public ulong frames_submitted;
        public ulong frames_sent;
        public ulong frames_answered;
        public ulong frames_skipped_local;
        public ulong frames_skipped_server;
        public ulong frames_lost;
        public ulong frame_errors;
        public ulong reconnects;
        public int connected;
        public double rtt_p50_ms;
        public double rtt_p99_ms;
    }

    /// <summary>The entry points of footfall.h. Per-frame calls take IntPtr handles and arrays of
    /// blittable structs (pinned by the marshaller, nothing allocated).</summary>
    public static class Native
    {
        public const string Library = "footfall_client";
        /// <summary>FF_ABI_VERSION these declarations were written for.</summary>
        public const int AbiVersion = 2;

        static bool checked_;

        /// <summary>Throws when the loaded library speaks another ABI (or cannot be loaded).
        /// FootfallClient.Connect calls it before anything else.</summary>
        public static void CheckAbi()
        {
            if (checked_) return;
            int version;
            try { version = ff_abi_version(); }
            catch (DllNotFoundException e)
            {
                throw new FootfallException(Status.FailedPrecondition,
                    "the native library " + Library + " was not found (" + e.Message + ")");
            }
            if (version != AbiVersion)
                throw new FootfallException(Status.FailedPrecondition,
                    Library + " has C ABI version " + version + ", these bindings need " + AbiVersion);
            checked_ = true;
        }

        /// <summary>A NUL-terminated UTF-8 string at `p` (null for IntPtr.Zero).</summary>
        public static unsafe string Utf8(IntPtr p)
        {
            if (p == IntPtr.Zero) return null;
            byte* b = (byte*)p;
            int n = 0;
            while (b[n] != 0) ++n;
            return System.Text.Encoding.UTF8.GetString(b, n);
        }

        /// <summary>A NUL-terminated UTF-8 copy of `s` in unmanaged memory (free with
        /// Marshal.FreeHGlobal); IntPtr.Zero for null.</summary>
        public static IntPtr AllocUtf8(string s)
        {
            if (s == null) return IntPtr.Zero;
            byte[] bytes = System.Text.Encoding.UTF8.GetBytes(s);
            IntPtr p = Marshal.AllocHGlobal(bytes.Length + 1);
            Marshal.Copy(bytes, 0, p, bytes.Length);
            Marshal.WriteByte(p, bytes.Length, 0);
            return p;
        }

        [DllImport(Library)] public static extern int ff_abi_version();
        [DllImport(Library)] public static extern IntPtr ff_status_name(Status status);

        [DllImport(Library)] public static extern Vec3 ff_position_to_canonical(EngineFrame frame, Vec3 position);
        [DllImport(Library)] public static extern Vec3 ff_position_from_canonical(EngineFrame frame, Vec3 position_m);
        [DllImport(Library)] public static extern Vec3 ff_direction_to_canonical(EngineFrame frame, Vec3 direction);
        [DllImport(Library)] public static extern Vec3 ff_direction_from_canonical(EngineFrame frame, Vec3 direction);
        [DllImport(Library)] public static extern Quat ff_orientation_to_canonical(EngineFrame frame, Quat orientation);
        [DllImport(Library)] public static extern Quat ff_orientation_from_canonical(EngineFrame frame, Quat orientation);

        [DllImport(Library)] public static extern void ff_client_options_init(out ClientOptions options);
        [DllImport(Library)] public static extern void ff_client_security_init(out ClientSecurityNative security);
        [DllImport(Library)]
        public static extern Status ff_client_connect_secure(IntPtr address, ref ClientOptions options,
            ref ClientSecurityNative security, out IntPtr client, byte[] error, UIntPtr error_size);
        [DllImport(Library)] public static extern void ff_client_close(IntPtr client);
        [DllImport(Library)] public static extern IntPtr ff_client_error_message(IntPtr client);
        [DllImport(Library)]
        public static extern Status ff_client_load_level(IntPtr client, IntPtr level_id, IntPtr path, out LevelInfo info);
        [DllImport(Library)]
        public static extern Status ff_client_upload_mesh(IntPtr client, IntPtr level_id, EngineFrame frame,
            float[] positions, UIntPtr position_float_count, uint[] indices, UIntPtr index_count, uint layer,
            out LevelInfo info);
        [DllImport(Library)]
        public static extern Status ff_client_upload_meshes(IntPtr client, IntPtr level_id, EngineFrame frame,
            MeshNative[] meshes, UIntPtr count, out LevelInfo info);
        [DllImport(Library)] public static extern Status ff_client_unload_level(IntPtr client, IntPtr level_id);
        [DllImport(Library)]
        public static extern Status ff_client_list_levels(IntPtr client, [Out] LevelInfo[] levels, UIntPtr capacity,
            out UIntPtr count);
        [DllImport(Library)]
        public static extern Status ff_client_raycast(IntPtr client, IntPtr level_id, EngineFrame frame, Ray[] rays,
            UIntPtr count, [Out] RayHit[] hits);

        [DllImport(Library)] public static extern void ff_session_options_init(out SessionOptionsNative options);
        [DllImport(Library)]
        public static extern Status ff_session_open(IntPtr client, ref SessionOptionsNative options, out IntPtr session);
        [DllImport(Library)] public static extern void ff_session_close(IntPtr session);
        [DllImport(Library)] public static extern IntPtr ff_session_error_message(IntPtr session);
        [DllImport(Library)]
        public static extern Status ff_session_submit(IntPtr session, ref FrameHeader header, CharacterPose[] characters,
            UIntPtr character_count, FootPose[] feet, UIntPtr foot_count, out ulong frame_id);
        [DllImport(Library)]
        public static extern Status ff_session_latest(IntPtr session, out CorrectionInfo info,
            [Out] CharacterCorrection[] characters, UIntPtr character_capacity, [Out] FootCorrection[] feet,
            UIntPtr foot_capacity);
        [DllImport(Library)]
        public static extern Status ff_session_correct(IntPtr session, ref FrameHeader header,
            CharacterPose[] characters, UIntPtr character_count, FootPose[] feet, UIntPtr foot_count, int timeout_ms,
            out CorrectionInfo info, [Out] CharacterCorrection[] out_characters, UIntPtr character_capacity,
            [Out] FootCorrection[] out_feet, UIntPtr foot_capacity);
        [DllImport(Library)]
        public static extern UIntPtr ff_session_character_error(IntPtr session, UIntPtr index, byte[] buffer,
            UIntPtr size);
        [DllImport(Library)] public static extern Status ff_session_get_stats(IntPtr session, out SessionStats stats);
    }
}
