// The Unity package's engine-independent code (Native, FootfallClient, FootfallSession,
// FootfallCharacters, LevelBuilder) under mono against a real footfall-server, as a console
// program run by ctest (label unity):
//   mono footfall_unity_tests.exe PATH/TO/footfall-server PATH/TO/footfall_c_abi_layout
// with LD_LIBRARY_PATH holding libfootfall_client.so. Prints "unity tests: ok" and exits 0.
using System;
using System.Diagnostics;
using System.IO;
using System.Reflection;
using System.Runtime.InteropServices;
using System.Text;
using System.Threading;
using Footfall;

static class FootfallTests
{
    static int failures_;

    static void Expect(bool condition, string what)
    {
        if (condition) return;
        ++failures_;
        Console.Error.WriteLine("FAILED: " + what);
    }

    static void Near(float actual, float expected, float tolerance, string what)
    {
        Expect(Math.Abs(actual - expected) <= tolerance,
               what + ": " + actual + " is not within " + tolerance + " of " + expected);
    }

    // ---- A real server on a real port --------------------------------------------------------

    sealed class Server : IDisposable
    {
        readonly string binary_;
        readonly string dir_;
        Process process_;
        int starts_;
        public string Address { get; private set; }

        public Server(string binary)
        {
            binary_ = binary;
            dir_ = Path.Combine(Path.GetTempPath(), "footfall-unity-test-" + Guid.NewGuid().ToString("N"));
            Directory.CreateDirectory(dir_);
            if (!Start("127.0.0.1:0")) throw new Exception("footfall-server did not start: " + Log());
        }

        string LogPath { get { return Path.Combine(dir_, "server-" + starts_ + ".log"); } }
        public string Log() { try { return File.ReadAllText(LogPath); } catch (IOException) { return ""; } }

        bool Start(string listen)
        {
            ++starts_;
            var info = new ProcessStartInfo("/bin/sh",
                "-c \"exec '" + binary_ + "' --listen " + listen + " --asset-root '" + dir_ +
                "' --threads 2 --no-demo > '" + LogPath + "' 2>&1\"");
            info.UseShellExecute = false;
            process_ = Process.Start(info);
            const string marker = "listening on ";
            var deadline = DateTime.UtcNow.AddSeconds(20);
            while (DateTime.UtcNow < deadline)
            {
                string log = Log();
                int at = log.IndexOf(marker, StringComparison.Ordinal);
                int end = at < 0 ? -1 : log.IndexOf('\n', at);
                if (end > 0)
                {
                    Address = log.Substring(at + marker.Length, end - at - marker.Length);
                    return true;
                }
                if (process_.HasExited) return false;
                Thread.Sleep(5);
            }
            return false;
        }

        // Ends the server at once, as a crash would.
        public void Kill()
        {
            if (process_ == null || process_.HasExited) return;
            process_.Kill();
            process_.WaitForExit();
        }

        // Starts it again on the same port.
        public bool Restart()
        {
            Kill();
            for (int attempt = 0; attempt < 50; ++attempt)
            {
                if (Start(Address)) return true;
                Thread.Sleep(50);
            }
            return false;
        }

        public void Dispose()
        {
            Kill();
            try { Directory.Delete(dir_, true); } catch (IOException) { }
        }
    }

    // ---- The level: a floor, a 30 cm step and the seed's fake stairs -------------------------

    const int FloorLayer = 0;      // Unity layer "Default"
    const int StepLayer = 8;       // a user layer -> footfall layer 3
    const int StairsLayer = 9;     // the fake stairs' steps -> footfall layer 4
    const int RampLayer = 10;      // their ramp -> footfall layer 5
    const int IgnoredLayer = 11;   // left out of the level

    static LevelBuilder BuildLevel()
    {
        var level = new LevelBuilder();
        level.LayerMap[StepLayer] = 3;
        level.LayerMap[StairsLayer] = 4;
        level.LayerMap[RampLayer] = 5;
        level.LayerMap[IgnoredLayer] = -1;
        // A flat 40 m x 40 m terrain at y = 0, 5 x 5 samples.
        var heights = new float[25];
        Expect(level.AddHeightfield(FloorLayer, new Vec3(-20, 0, -20), 40, 40, heights, 5, 5), "terrain added");
        // A 30 cm step: a box from x 4..6, z -1..1 (its corners, bit 0 = +x, 1 = +y, 2 = +z).
        Expect(level.AddBox(StepLayer, Box(4, 6, 0, 0.3f, -1, 1)), "step added");
        // Fake stairs at x 10..12: three 20 cm steps (layer 9) and a ramp over them (layer 10).
        for (int i = 0; i < 3; ++i)
            level.AddBox(StairsLayer, Box(10, 12, 0, 0.2f * (i + 1), 2 + i, 3 + i));
        level.AddTriangles(RampLayer, new[] { new Vec3(10, 0, 2), new Vec3(12, 0, 2), new Vec3(12, 0.6f, 5), new Vec3(10, 0.6f, 5) },
                           4, new[] { 0, 2, 1, 0, 3, 2 }, 6);
        // A box on a layer left out: never uploaded.
        Expect(!level.AddBox(IgnoredLayer, Box(-6, -4, 0, 1, -1, 1)), "ignored layer left out");
        return level;
    }

    static Vec3[] Box(float x0, float x1, float y0, float y1, float z0, float z1)
    {
        var c = new Vec3[8];
        for (int i = 0; i < 8; ++i)
            c[i] = new Vec3((i & 1) != 0 ? x1 : x0, (i & 2) != 0 ? y1 : y0, (i & 4) != 0 ? z1 : z0);
        return c;
    }

    static void TestLevel(FootfallClient client)
    {
        LevelBuilder level = BuildLevel();
        Expect(level.MapMask((1 << StairsLayer) | (1 << IgnoredLayer)) == 1u << 4, "mask mapped");
        LevelInfo info = level.Upload(client, "unity", EngineFrame.Unity);
        Expect(info.LevelId == "unity", "level id from the fixed buffer: " + info.LevelId);
        Expect(info.version == 1, "version 1");
        Expect(info.triangle_count == (ulong)level.TriangleCount, "every triangle uploaded");
        Expect(info.triangle_count == 32 + 12 + 36 + 2, "terrain 32, step 12, stairs 36, ramp 2: " + info.triangle_count);

        var rays = new Ray[4];
        var hits = new RayHit[4];
        for (int i = 0; i < 4; ++i) { rays[i].direction = new Vec3(0, -1, 0); rays[i].layer_mask = 0xFFFFFFFFu; }
        rays[0].origin = new Vec3(0, 2, 0);        // floor
        rays[1].origin = new Vec3(5, 2, 0);        // the step
        rays[2].origin = new Vec3(11, 2, 2.5f);    // the first stair, all layers
        rays[3].origin = new Vec3(11, 2, 2.5f);    // the same, seeing only the ramp
        rays[3].layer_mask = 1u << 5;
        client.Raycast("unity", EngineFrame.Unity, rays, hits, 4);
        Expect(hits[0].hit == 1 && hits[0].layer == 0, "floor on layer 0");
        Near(hits[0].point.y, 0, 1e-4f, "floor height");
        Expect(hits[1].hit == 1 && hits[1].layer == 3, "step on footfall layer 3: " + hits[1].layer);
        Near(hits[1].point.y, 0.3f, 1e-4f, "step height");
        Expect(hits[2].hit == 1 && hits[2].layer == 4, "stair on layer 4: " + hits[2].layer);
        Near(hits[2].point.y, 0.2f, 1e-4f, "stair height");
        Expect(hits[3].hit == 1 && hits[3].layer == 5, "ramp on layer 5");
        Near(hits[3].point.y, 0.1f, 1e-3f, "ramp height under the first stair");
        rays[0].origin = new Vec3(-5, 2, 0);        // where the ignored box would be
        client.Raycast("unity", EngineFrame.Unity, rays, hits, 1);
        Near(hits[0].point.y, 0, 1e-4f, "no box on the ignored layer");

        bool threw = false;
        try { client.LoadLevel("x", "missing.obj"); }
        catch (FootfallException e)
        {
            threw = e.Status != Status.Ok && e.Message.Contains("missing.obj") && e.Message.StartsWith(e.StatusName + ": ");
        }
        Expect(threw, "a failed load throws with the status name and the file");

        // A malformed mesh: the server's message names the mesh and the index.
        var bad = new LevelMesh { Name = "broken", Layer = 0, Positions = new float[] { 0, 0, 0, 1, 0, 0, 0, 0, 1 },
                                  PositionFloatCount = 9, Indices = new uint[] { 0, 1, 7 }, IndexCount = 3 };
        threw = false;
        try { client.UploadMeshes("bad", EngineFrame.Unity, new[] { bad }, 1); }
        catch (FootfallException e)
        {
            threw = e.Status == Status.InvalidArgument && e.Message.Contains("meshes[0].indices[2] is 7");
            Console.WriteLine("malformed mesh: " + e.Message);
        }
        Expect(threw, "a malformed mesh is refused, naming the index");
        Expect(client.ListLevels().Length == 1, "one level listed");
    }

    // ---- Frames in Unity's frame -------------------------------------------------------------

    // Character `id` standing at (x, z) facing +Z, both feet 2 cm high (ankle at 10 cm above
    // `groundY`), contact curves 1 (the seed's LeftFootIK / RightFootIK).
    static void AddStanding(FootfallSession s, ulong id, float x, float groundY, float z)
    {
        s.AddCharacter(id, new Vec3(x, groundY, z), Quat.Identity, new Vec3(0, 0, 0));
        for (int k = 0; k < 2; ++k)
        {
            int foot = s.AddFoot(new Vec3(x + (k == 0 ? -0.1f : 0.1f), groundY + 0.1f, z), Quat.Identity);
            s.SetToe(foot, new Vec3(x + (k == 0 ? -0.1f : 0.1f), groundY + 0.05f, z + 0.12f));
            s.SetContact(foot, 1.0f);
        }
    }

    static bool WaitForAnswer(FootfallCharacters characters, ref long frame, Action<FootfallSession> pose,
                              Func<FootfallSession, bool> done, int timeoutMs = 5000)
    {
        var deadline = DateTime.UtcNow.AddMilliseconds(timeoutMs);
        while (DateTime.UtcNow < deadline)
        {
            characters.BeginFrame(++frame);
            if (characters.Session.Info.available != 0 && done(characters.Session)) return true;
            pose(characters.Session);
            characters.EndFrame(frame, frame / 60.0);
            Thread.Sleep(5);
        }
        return false;
    }

    static void TestStream(FootfallClient client)
    {
        var settings = new SolverSettings();
        settings.SmoothingHz = 0; // every answer shows its own frame
        var session = client.OpenSession(new SessionOptions { LevelId = "unity", Frame = EngineFrame.Unity, Settings = settings });
        using (var characters = new FootfallCharacters(session))
        {
            long frame = 0;
            Action<FootfallSession> pose = s => { AddStanding(s, 1, 0, 0, 0); AddStanding(s, 2, 5, 0.3f, 0); };
            Expect(WaitForAnswer(characters, ref frame, pose, s => s.CharacterCount == 2), "a streamed answer");
            FootTarget left, right;
            Expect(characters.TryGetFoot(1, 0, 1.0f, out left) && characters.TryGetFoot(1, 1, 1.0f, out right), "both feet");
            Near(left.position.y, 0.08f, 0.01f, "left foot on the floor (Unity y)");
            Near(left.position.x, -0.1f, 0.01f, "left foot stays left (Unity x, not mirrored)");
            Near(left.position.z, 0.0f, 0.02f, "left foot where it was (Unity z)");
            Expect(left.grounded && left.positionWeight > 0.9f, "planted foot has weight");
            FootTarget onStep;
            Expect(characters.TryGetFoot(2, 0, 1.0f, out onStep), "character on the step");
            Near(onStep.position.y, 0.38f, 0.01f, "foot on the 30 cm step");
            FootTarget half;
            characters.TryGetFoot(1, 0, 0.5f, out half);
            Near(half.positionWeight, 0.5f * left.positionWeight, 1e-5f, "the component weight scales");
            Vec3 pelvis;
            Expect(characters.TryGetPelvis(1, 1.0f, out pelvis), "pelvis offset");

            // Per-character errors are values: character 2's NaN ankle, character 1 answered.
            Func<FootfallSession, bool> errorSeen = s =>
            {
                int i;
                return s.TryFind(2, out i) && s.Characters[i].has_error != 0;
            };
            pose = s =>
            {
                AddStanding(s, 1, 0, 0, 0);
                AddStanding(s, 2, 5, 0.3f, 0);
                s.AddFoot(new Vec3(float.NaN, 0, 0), Quat.Identity);
            };
            Expect(WaitForAnswer(characters, ref frame, pose, errorSeen), "a frame with a bad character answered");
            string error = characters.CharacterError(2);
            Expect(error != null && error.Contains("NaN"), "the bad character's error names the NaN: " + error);
            Expect(characters.CharacterError(1) == null && characters.TryGetFoot(1, 0, 1, out left), "the good one solved");
            Expect(!characters.TryGetFoot(2, 0, 1, out onStep) && onStep.positionWeight == 0, "no target for the bad one");
            int index;
            session.TryFind(2, out index);
            bool threw = false;
            try { session.ThrowIfCharacterError(index); }
            catch (FootfallException e) { threw = e.Status == Status.InvalidArgument && e.Message.Contains("NaN"); }
            Expect(threw, "or as an exception");

            // The fake stairs: feet see the steps, the body the ramp.
            var stairs = new SolverSettings();
            stairs.IkLayerMask = (1u << 0) | (1u << 4);
            stairs.BodyLayerMask = (1u << 0) | (1u << 5);
            session.SetSettings(stairs);
            pose = s => AddStanding(s, 3, 11, 0.2f, 2.5f);
            Func<FootfallSession, bool> onStairs = s =>
            {
                int i;
                return s.TryFind(3, out i) && s.Characters[i].grounded != 0 && s.Characters[i].ground_height < 0.15f;
            };
            Expect(WaitForAnswer(characters, ref frame, pose, onStairs), "the body on the ramp");
            session.TryFind(3, out index);
            Near(session.Characters[index].ground_height, 0.1f, 0.03f, "body ground: the ramp");
            FootTarget stair;
            characters.TryGetFoot(3, 0, 1, out stair);
            Near(stair.position.y, 0.28f, 0.01f, "feet on the 20 cm stair");
        }
    }

    // ---- Every setting reaches the server -------------------------------------------------

    static string Snake(string pascal)
    {
        var b = new StringBuilder();
        for (int i = 0; i < pascal.Length; ++i)
        {
            char c = pascal[i];
            if (char.IsUpper(c) && i > 0) b.Append('_');
            b.Append(char.ToLowerInvariant(c));
        }
        return b.ToString();
    }

    static void TestSettings(FootfallClient client)
    {
        using (var session = client.OpenSession(new SessionOptions { LevelId = "unity", Frame = EngineFrame.Unity }))
        {
            int floats = 0;
            uint bits = 0;
            foreach (PropertyInfo p in typeof(SolverSettings).GetProperties())
            {
                object boxed = new SolverSettings();
                if (p.PropertyType == typeof(float)) p.SetValue(boxed, -1.0f);
                else if (p.PropertyType == typeof(uint)) p.SetValue(boxed, p.Name == "ProbeCount" ? 4u : 0u);
                else if (p.PropertyType == typeof(bool)) p.SetValue(boxed, false);
                else if (p.PropertyType == typeof(Algorithm)) p.SetValue(boxed, Algorithm.Ankle);
                var s = (SolverSettings)boxed;
                Expect(s.set_fields != 0 && (s.set_fields & (s.set_fields - 1)) == 0, p.Name + " sets one bit");
                bits |= s.set_fields;
                session.SetSettings(s);
                session.BeginFrame();
                AddStanding(session, 1, 0, 0, 0);
                string expected = p.PropertyType == typeof(float) ? "settings." + Snake(p.Name) + " is -1"
                                : p.Name == "ProbeCount" ? "settings.probe_count is 4" : null;
                try
                {
                    session.Correct(++floats, 5000);
                    Expect(expected == null, p.Name + " = -1 was accepted");
                }
                catch (FootfallException e)
                {
                    Expect(expected != null && e.Status == Status.InvalidArgument && e.Message.Contains(expected),
                           p.Name + ": " + e.Message + " (expected " + expected + ")");
                }
            }
            Expect(bits == SolverSettings.SetAll, "every FF_SET_* bit has a property: " + bits.ToString("x"));
            // Accepted ones take effect: a 20 cm ankle.
            var height = new SolverSettings();
            height.FootHeightM = 0.2f;
            height.SmoothingHz = 0;
            height.FootLock = false;
            height.IkLayerMask = 0xFFFFFFFFu; // the loop above left them 0 (accepted: no range)
            height.BodyLayerMask = 0xFFFFFFFFu;
            session.SetSettings(height);
            session.BeginFrame();
            AddStanding(session, 1, 0, 0, 0);
            session.Correct(100, 5000);
            Near(session.Feet[0].ik_position.y, 0.2f, 0.01f, "foot_height_m from C# moves the target");
            // A per-character override reaches that character only.
            session.BeginFrame();
            AddStanding(session, 1, 0, 0, 0);
            int second = session.AddCharacter(2, new Vec3(2, 0, 0), Quat.Identity, new Vec3(0, 0, 0));
            session.AddFoot(new Vec3(2, 0.1f, 0), Quat.Identity);
            var low = new SolverSettings();
            low.FootHeightM = 0.05f;
            session.SetCharacterOverride(second, low);
            session.Correct(101, 5000);
            Near(session.Feet[0].ik_position.y, 0.2f, 0.01f, "stream settings for the first");
            Near(session.Feet[2].ik_position.y, 0.05f, 0.01f, "override for the second");
        }
    }

    // ---- No garbage per frame ----------------------------------------------------------------

    static void TestNoAllocation(FootfallClient client)
    {
        var session = client.OpenSession(new SessionOptions { LevelId = "unity", Frame = EngineFrame.Unity });
        using (var characters = new FootfallCharacters(session))
        {
            const int kCharacters = 100; // packed form from 64 up
            long frame = 0;
            Action<FootfallSession> pose = s =>
            {
                for (int c = 0; c < kCharacters; ++c) AddStanding(s, (ulong)(c + 1), (c % 10) - 5, 0, (c / 10) - 5);
            };
            Func<FootfallSession, bool> all = s => s.CharacterCount == kCharacters;
            Expect(WaitForAnswer(characters, ref frame, pose, all), "100 characters answered");
            // The frame loop of a game: measured after the warm-up, over 300 frames.
            float sum = 0;
            FootTarget t;
            Vec3 pelvis;
            long answered = 0;
            long before = GC.GetAllocatedBytesForCurrentThread();
            for (int f = 0; f < 300; ++f)
            {
                characters.BeginFrame(++frame);
                for (int c = 0; c < kCharacters; ++c)
                {
                    ulong id = (ulong)(c + 1);
                    AddStandingNoClosure(session, id, (c % 10) - 5, (c / 10) - 5);
                    if (characters.TryGetFoot(id, 0, 1, out t)) sum += t.position.y;
                    if (characters.TryGetFoot(id, 1, 1, out t)) sum += t.position.y;
                    characters.TryGetPelvis(id, 1, out pelvis);
                }
                if (session.Info.available != 0) ++answered;
                characters.EndFrame(frame, frame / 60.0);
                if (f % 10 == 0) Thread.Sleep(1);
            }
            long allocated = GC.GetAllocatedBytesForCurrentThread() - before;
            // The counter sees this thread's allocations (so the assertion below can fail).
            long probe = GC.GetAllocatedBytesForCurrentThread();
            pelvis = new Vec3[16][0];
            Expect(GC.GetAllocatedBytesForCurrentThread() - probe >= 16 * 12, "the allocation counter counts");
            Console.WriteLine("no-allocation loop: 300 frames of " + kCharacters + " characters, " + allocated +
                              " bytes allocated, " + answered + " frames with an answer, sum " + sum);
            Expect(allocated == 0, "no allocation per frame: " + allocated + " bytes in 300 frames");
            Expect(answered == 300 && characters.LastError == null, "answered throughout: " + characters.LastError);
        }
    }

    static void AddStandingNoClosure(FootfallSession s, ulong id, float x, float z)
    {
        AddStanding(s, id, x, 0, z);
    }

    // ---- The server goes away and comes back -------------------------------------------------

    static void TestReconnect(Server server, FootfallClient client)
    {
        var session = client.OpenSession(new SessionOptions
        {
            LevelId = "unity", Frame = EngineFrame.Unity, FadeTimeMs = 200, ReconnectMaxMs = 200,
        });
        using (var characters = new FootfallCharacters(session))
        {
            long frame = 0;
            Action<FootfallSession> pose = s => AddStanding(s, 1, 0, 0, 0);
            FootTarget t;
            Expect(WaitForAnswer(characters, ref frame, pose, s => s.CharacterCount == 1), "answered before");
            server.Kill();
            // Away: the weights fade to 0 (the animation as it is); nothing blocks or throws.
            Expect(WaitForAnswer(characters, ref frame, pose,
                                 s => { characters.TryGetFoot(1, 0, 1, out t); return t.positionWeight == 0; }),
                   "faded out while the server is away");
            Expect(characters.Session.Info.connected == 0, "not connected");
            Expect(server.Restart(), "server restarted on the same port: " + server.Log());
            // A new server has no level: upload it again (what FootfallLevel does on reconnect).
            LevelInfo info = new LevelInfo();
            var deadline = DateTime.UtcNow.AddSeconds(10);
            while (DateTime.UtcNow < deadline)
            {
                try { info = BuildLevel().Upload(client, "unity", EngineFrame.Unity); break; }
                catch (FootfallException) { Thread.Sleep(50); }
            }
            Expect(info.version == 1, "level uploaded to the new server");
            Expect(WaitForAnswer(characters, ref frame, pose,
                                 s => s.Info.weight_scale == 1 && s.Info.connected != 0 && characters.TryGetFoot(1, 0, 1, out t) && t.positionWeight > 0.9f,
                                 10000),
                   "answers again after the restart");
            Expect(characters.Session.Stats().reconnects >= 1, "a reconnect counted");
        }
    }

    // ---- No server at all: nothing blocks, nothing throws, no targets -----------------------

    static void TestNoServer()
    {
        var settings = new SolverSettings();
        FootfallCharacters a = FootfallCharacters.Acquire("127.0.0.1:1", "none", EngineFrame.Unity, settings);
        FootfallCharacters b = FootfallCharacters.Acquire("127.0.0.1:1", "none", EngineFrame.Unity, settings);
        FootfallCharacters other = FootfallCharacters.Acquire("127.0.0.1:1", "other", EngineFrame.Unity, settings);
        Expect(ReferenceEquals(a, b) && !ReferenceEquals(a, other), "shared per address and level");
        FootTarget t;
        Vec3 pelvis;
        for (long frame = 1; frame <= 20; ++frame)
        {
            a.BeginFrame(frame);
            AddStanding(a.Session, 1, 0, 0, 0);
            Expect(!a.TryGetFoot(1, 0, 1, out t) && t.positionWeight == 0, "no target without a server");
            Expect(!a.TryGetPelvis(1, 1, out pelvis), "no pelvis offset without a server");
            a.EndFrame(frame, frame / 60.0);
        }
        Expect(a.Session.Info.available == 0 && a.LastError == null, "no answer, no error: the animation as it is");
        FootfallCharacters.Release(b);
        a.BeginFrame(21); // still open after one release
        FootfallCharacters.Release(a);
        bool closed = false;
        try { a.Session.Latest(); }
        catch (ObjectDisposedException) { closed = true; }
        Expect(closed, "the last release closes the stream");
        FootfallCharacters.Release(other);
    }

    // ---- Native.cs matches footfall.h field for field ---------------------------------------

    static void TestLayout(string layoutProgram)
    {
        var info = new ProcessStartInfo(layoutProgram) { UseShellExecute = false, RedirectStandardOutput = true };
        Process p = Process.Start(info);
        string output = p.StandardOutput.ReadToEnd();
        p.WaitForExit();
        Expect(p.ExitCode == 0 && output.Length > 0, "the layout program ran");
        var listed = new System.Collections.Generic.Dictionary<string, System.Collections.Generic.HashSet<string>>();
        int checks = 0;
        foreach (string line in output.Split('\n'))
        {
            string[] w = line.Split(' ');
            if (w.Length != 3) continue;
            Type t = typeof(Native).Assembly.GetType("Footfall." + w[0]);
            if (t == null) { Expect(false, "no C# struct " + w[0]); continue; }
            long expected = long.Parse(w[2]);
            if (!listed.ContainsKey(w[0])) listed[w[0]] = new System.Collections.Generic.HashSet<string>();
            if (w[1] == "-")
            {
                Expect(Marshal.SizeOf(t) == expected, w[0] + " is " + Marshal.SizeOf(t) + " bytes, the C struct " + expected);
            }
            else
            {
                listed[w[0]].Add(w[1]);
                long actual = -1;
                try { actual = (long)Marshal.OffsetOf(t, w[1]); } catch (ArgumentException) { }
                Expect(actual == expected, w[0] + "." + w[1] + " at " + actual + ", in C at " + expected);
            }
            ++checks;
        }
        // And the C# structs have no field that C does not (Vec3 / Quat list a few only).
        foreach (var pair in listed)
        {
            if (pair.Key == "Vec3" || pair.Key == "Quat") continue;
            foreach (FieldInfo f in typeof(Native).Assembly.GetType("Footfall." + pair.Key)
                         .GetFields(BindingFlags.Public | BindingFlags.NonPublic | BindingFlags.Instance))
                Expect(pair.Value.Contains(f.Name), pair.Key + "." + f.Name + " is not in footfall.h");
        }
        Console.WriteLine("layout: " + checks + " sizes and offsets match footfall.h");
        Expect(checks > 150, "the layout program listed the structs: " + checks);
    }

    static int Main(string[] args)
    {
        if (args.Length != 2)
        {
            Console.Error.WriteLine("usage: footfall_unity_tests.exe PATH/TO/footfall-server PATH/TO/footfall_c_abi_layout");
            return 2;
        }
        Run("layout", () => TestLayout(args[1]));
        Native.CheckAbi();
        Expect(Native.ff_abi_version() == Native.AbiVersion, "ABI version");
        Expect(FootfallException.NameOf(Status.NotFound) == "NOT_FOUND", "status names");

        var quick = ClientOptions.Defaults();
        quick.connect_timeout_ms = 200;
        bool unavailable = false;
        try { FootfallClient.Connect("127.0.0.1:1", quick).Dispose(); }
        catch (FootfallException e) { unavailable = e.Status == Status.Unavailable && e.StatusName == "UNAVAILABLE"; }
        Expect(unavailable, "no server: Unavailable");
        Run("no server", TestNoServer);

        using (var server = new Server(args[0]))
        using (FootfallClient client = FootfallClient.Connect(server.Address))
        {
            Run("level", () => TestLevel(client));
            Run("stream", () => TestStream(client));
            Run("settings", () => TestSettings(client));
            Run("no allocation", () => TestNoAllocation(client));
            Run("reconnect", () => TestReconnect(server, client));
            if (failures_ > 0) Console.Error.WriteLine(server.Log());
        }
        if (failures_ > 0)
        {
            Console.Error.WriteLine("unity tests: " + failures_ + " failed");
            return 1;
        }
        Console.WriteLine("unity tests: ok");
        return 0;
    }

    static void Run(string name, Action test)
    {
        int before = failures_;
        try { test(); }
        catch (Exception e)
        {
            ++failures_;
            Console.Error.WriteLine("FAILED: " + name + " threw " + e);
        }
        Console.WriteLine((failures_ == before ? "ok: " : "FAILED: ") + name);
    }
}
