// FootfallClient: a connection to a footfall-server over the C ABI (levels, raycasts,
// sessions). Not UnityEngine-dependent. Every failure is a FootfallException carrying the
// gRPC status and the server's message. Calls other than a session's per-frame ones have a
// deadline (ClientOptions) and may block up to it: call them at load time, not every frame.
// Thread-safety: a client may be used from any thread.
using System;
using System.Runtime.InteropServices;

namespace Footfall
{
    /// <summary>A failed footfall call: the gRPC status, its name ("NOT_FOUND") and the message.</summary>
    public sealed class FootfallException : Exception
    {
        public Status Status { get; private set; }
        public string StatusName { get; private set; }

        public FootfallException(Status status, string message)
            : base(NameOf(status) + ": " + message)
        {
            Status = status;
            StatusName = NameOf(status);
        }

        /// <summary>"OK", "NOT_FOUND", ... as ff_status_name spells them.</summary>
        public static string NameOf(Status status)
        {
            try { return Native.Utf8(Native.ff_status_name(status)) ?? status.ToString(); }
            catch (DllNotFoundException) { return status.ToString(); }
        }
    }

    /// <summary>Owns an ff_client*; ff_client_close on release (also from the finalizer).</summary>
    public sealed class ClientHandle : SafeHandle
    {
        public ClientHandle() : base(IntPtr.Zero, true) { }
        public ClientHandle(IntPtr handle) : base(IntPtr.Zero, true) { SetHandle(handle); }
        public override bool IsInvalid { get { return handle == IntPtr.Zero; } }
        protected override bool ReleaseHandle()
        {
            Native.ff_client_close(handle);
            return true;
        }
    }

    /// <summary>Transport security of a connection: PEM text (not paths) and a bearer token.</summary>
    public sealed class ClientSecurity
    {
        public bool Tls;
        public string TlsRootCertsPem;
        public string TlsClientCertPem;
        public string TlsClientKeyPem;
        public string TlsServerName;
        public string AuthToken;
    }

    /// <summary>Options of FootfallClient.OpenSession (ff_session_options).</summary>
    public sealed class SessionOptions
    {
        public string LevelId = "";                    // level of every frame
        public EngineFrame Frame = EngineFrame.Unity;  // poses in and corrections out
        public SolverSettings Settings;                // sticky for every stream (set_fields 0 = none)
        public uint PackedMinCharacters = 64;          // 0 = never packed
        public int FadeTimeMs = 300;                   // fade to the animation when the server is away
        public int StaleAfterMs = 250;
        public int ReconnectMinMs = 100;
        public int ReconnectMaxMs = 2000;
        public int StallTimeoutMs = 3000;
    }

    public sealed class FootfallClient : IDisposable
    {
        readonly ClientHandle handle_;

        FootfallClient(ClientHandle handle) { handle_ = handle; }

        /// <summary>Connects to "host:port" or "unix:/path". Throws FootfallException
        /// (Unavailable when the server cannot be reached within connect_timeout_ms and
        /// require_connection is set; FailedPrecondition when the native library is missing or
        /// of another ABI version).</summary>
        public static FootfallClient Connect(string address, ClientOptions? options = null,
                                             ClientSecurity security = null)
        {
            if (address == null) throw new ArgumentNullException("address");
            Native.CheckAbi();
            ClientOptions o = options ?? ClientOptions.Defaults();
            ClientSecurityNative s;
            Native.ff_client_security_init(out s);
            IntPtr addr = Native.AllocUtf8(address);
            try
            {
                if (security != null)
                {
                    s.tls = security.Tls ? 1 : 0;
                    s.tls_root_certs_pem = Native.AllocUtf8(security.TlsRootCertsPem);
                    s.tls_client_cert_pem = Native.AllocUtf8(security.TlsClientCertPem);
                    s.tls_client_key_pem = Native.AllocUtf8(security.TlsClientKeyPem);
                    s.tls_server_name = Native.AllocUtf8(security.TlsServerName);
                    s.auth_token = Native.AllocUtf8(security.AuthToken);
                }
                byte[] error = new byte[512];
                IntPtr client;
                Status status = Native.ff_client_connect_secure(addr, ref o, ref s, out client, error,
                                                                (UIntPtr)error.Length);
                if (status != Status.Ok)
                {
                    int n = Array.IndexOf(error, (byte)0);
                    throw new FootfallException(status,
                        System.Text.Encoding.UTF8.GetString(error, 0, n < 0 ? error.Length : n));
                }
                return new FootfallClient(new ClientHandle(client));
            }
            finally
            {
                Marshal.FreeHGlobal(addr);
                Marshal.FreeHGlobal(s.tls_root_certs_pem);
                Marshal.FreeHGlobal(s.tls_client_cert_pem);
                Marshal.FreeHGlobal(s.tls_client_key_pem);
                Marshal.FreeHGlobal(s.tls_server_name);
                Marshal.FreeHGlobal(s.auth_token);
            }
        }

        public void Dispose() { handle_.Dispose(); }

        internal IntPtr Raw
        {
            get
            {
                if (handle_.IsClosed) throw new ObjectDisposedException("FootfallClient");
                return handle_.DangerousGetHandle();
            }
        }

        void Check(Status status)
        {
            if (status != Status.Ok)
                throw new FootfallException(status, Native.Utf8(Native.ff_client_error_message(Raw)));
        }

        /// <summary>Loads `path` (relative to the server's asset root) as `levelId`.</summary>
        public LevelInfo LoadLevel(string levelId, string path)
        {
            IntPtr id = Native.AllocUtf8(levelId), p = Native.AllocUtf8(path);
            try
            {
                LevelInfo info;
                Check(Native.ff_client_load_level(Raw, id, p, out info));
                return info;
            }
            finally { Marshal.FreeHGlobal(id); Marshal.FreeHGlobal(p); }
        }

        /// <summary>Uploads one mesh as `levelId` (replacing a level of that id): x y z per vertex
        /// in `frame`, three indices per triangle, one layer 0..31.</summary>
        public LevelInfo UploadMesh(string levelId, EngineFrame frame, float[] positions, uint[] indices,
                                    uint layer = 0)
        {
            IntPtr id = Native.AllocUtf8(levelId);
            try
            {
                LevelInfo info;
                Check(Native.ff_client_upload_mesh(Raw, id, frame, positions, (UIntPtr)positions.Length,
                                                   indices, (UIntPtr)indices.Length, layer, out info));
                return info;
            }
            finally { Marshal.FreeHGlobal(id); }
        }

        /// <summary>Uploads several meshes, each on its own layer, as one level (see LevelBuilder).</summary>
        public LevelInfo UploadMeshes(string levelId, EngineFrame frame, LevelMesh[] meshes, int count)
        {
            if (count < 0 || count > meshes.Length) throw new ArgumentOutOfRangeException("count");
            IntPtr id = Native.AllocUtf8(levelId);
            var native = new MeshNative[count];
            var pins = new GCHandle[2 * count];
            try
            {
                for (int i = 0; i < count; ++i)
                {
                    LevelMesh m = meshes[i];
                    pins[2 * i] = GCHandle.Alloc(m.Positions, GCHandleType.Pinned);
                    pins[2 * i + 1] = GCHandle.Alloc(m.Indices, GCHandleType.Pinned);
                    native[i].name = Native.AllocUtf8(m.Name);
                    native[i].positions = pins[2 * i].AddrOfPinnedObject();
                    native[i].position_float_count = (UIntPtr)m.PositionFloatCount;
                    native[i].indices = pins[2 * i + 1].AddrOfPinnedObject();
                    native[i].index_count = (UIntPtr)m.IndexCount;
                    native[i].layer = m.Layer;
                }
                LevelInfo info;
                Check(Native.ff_client_upload_meshes(Raw, id, frame, native, (UIntPtr)count, out info));
                return info;
            }
            finally
            {
                Marshal.FreeHGlobal(id);
                for (int i = 0; i < count; ++i) Marshal.FreeHGlobal(native[i].name);
                foreach (GCHandle pin in pins) if (pin.IsAllocated) pin.Free();
            }
        }

        public void UnloadLevel(string levelId)
        {
            IntPtr id = Native.AllocUtf8(levelId);
            try { Check(Native.ff_client_unload_level(Raw, id)); }
            finally { Marshal.FreeHGlobal(id); }
        }

        public LevelInfo[] ListLevels()
        {
            var levels = new LevelInfo[16];
            UIntPtr count;
            Check(Native.ff_client_list_levels(Raw, levels, (UIntPtr)levels.Length, out count));
            if ((int)count > levels.Length)
            {
                levels = new LevelInfo[(int)count];
                Check(Native.ff_client_list_levels(Raw, levels, (UIntPtr)levels.Length, out count));
            }
            Array.Resize(ref levels, Math.Min((int)count, levels.Length));
            return levels;
        }

        /// <summary>Casts rays[0..count) into `hits` (room for count). Distances in the frame's unit.</summary>
        public void Raycast(string levelId, EngineFrame frame, Ray[] rays, RayHit[] hits, int count)
        {
            if (count < 0 || count > rays.Length || count > hits.Length)
                throw new ArgumentOutOfRangeException("count");
            IntPtr id = Native.AllocUtf8(levelId);
            try { Check(Native.ff_client_raycast(Raw, id, frame, rays, (UIntPtr)count, hits)); }
            finally { Marshal.FreeHGlobal(id); }
        }

        /// <summary>Opens a correction stream (never waits for the server: it connects and
        /// reconnects in the background).</summary>
        public FootfallSession OpenSession(SessionOptions options)
        {
            if (options == null) throw new ArgumentNullException("options");
            SessionOptionsNative o;
            Native.ff_session_options_init(out o);
            o.level_id = Native.AllocUtf8(options.LevelId ?? "");
            o.frame = options.Frame;
            o.packed_min_characters = options.PackedMinCharacters;
            o.fade_time_ms = options.FadeTimeMs;
            o.stale_after_ms = options.StaleAfterMs;
            o.reconnect_min_ms = options.ReconnectMinMs;
            o.reconnect_max_ms = options.ReconnectMaxMs;
            o.stall_timeout_ms = options.StallTimeoutMs;
            IntPtr settings = IntPtr.Zero;
            if (options.Settings.set_fields != 0)
            {
                settings = Marshal.AllocHGlobal(Marshal.SizeOf(typeof(SolverSettings)));
                Marshal.StructureToPtr(options.Settings, settings, false);
                o.settings = settings;
            }
            try
            {
                IntPtr session;
                Check(Native.ff_session_open(Raw, ref o, out session));
                return new FootfallSession(new SessionHandle(session), options.Frame);
            }
            finally
            {
                Marshal.FreeHGlobal(o.level_id);
                Marshal.FreeHGlobal(settings);
            }
        }
    }

    /// <summary>One piece of a level for FootfallClient.UploadMeshes: x y z per vertex (world,
    /// in the upload's frame), three indices per triangle, one layer. The arrays may be larger
    /// than the counts (they are reused by LevelBuilder).</summary>
    public sealed class LevelMesh
    {
        public string Name;
        public uint Layer;
        public float[] Positions = new float[0];
        public int PositionFloatCount;
        public uint[] Indices = new uint[0];
        public int IndexCount;
    }
}
