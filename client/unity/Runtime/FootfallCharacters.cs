// FootfallCharacters: the once-a-frame rhythm shared by every character of one session, and the
// mapping from an answer to what an Animator's IK takes. Not UnityEngine-dependent (the
// MonoBehaviour FootfallFootIK is a thin layer over it, converting Vector3 / Quaternion).
//
// Per engine frame N, in any order of characters:
//   characters.BeginFrame(N)    first call of frame N: reads the newest answer, starts a new pose frame
//   ... each character: adds its animated pose, applies TryGetFoot / TryGetPelvis of its id ...
//   characters.EndFrame(N, t)   first call after the poses of frame N: submits them (never blocks)
// The answer applied in frame N is the one to frame N-1's poses (or older while the server is
// slow); its weights fade to 0 while the server is away, so the feet return to the animation.
using System;
using System.Collections.Generic;

namespace Footfall
{
    /// <summary>What the IK of one foot takes: goal position and rotation (the session's frame)
    /// and the weights (Unity: SetIKPosition/Rotation, SetIKPositionWeight/RotationWeight).</summary>
    public struct FootTarget
    {
        public Vec3 position;
        public Quat rotation;
        public float positionWeight; // 0..1; 0 = the animation as it is
        public float rotationWeight;
        public bool grounded;
        public bool locked;
    }

    public sealed class FootfallCharacters : IDisposable
    {
        readonly FootfallClient client_; // owned when given by Open
        readonly FootfallSession session_;
        long frame_ = long.MinValue;
        bool submitted_;
        string lastError_;

        public FootfallCharacters(FootfallSession session) { session_ = session; }

        FootfallCharacters(FootfallClient client, FootfallSession session)
        {
            client_ = client;
            session_ = session;
        }

        /// <summary>Connects without waiting (the session connects and reconnects in the
        /// background, so a missing server never stalls the caller) and opens a session in
        /// `frame` on `levelId`. Throws FootfallException only for bad arguments or a missing
        /// native library.</summary>
        public static FootfallCharacters Open(string address, string levelId, EngineFrame frame,
                                              SolverSettings settings)
        {
            ClientOptions options = ClientOptions.Defaults();
            options.connect_timeout_ms = 0;
            options.require_connection = 0;
            FootfallClient client = FootfallClient.Connect(address, options);
            try
            {
                var session = client.OpenSession(new SessionOptions
                {
                    LevelId = levelId, Frame = frame, Settings = settings,
                });
                return new FootfallCharacters(client, session);
            }
            catch
            {
                client.Dispose();
                throw;
            }
        }

        public FootfallSession Session { get { return session_; } }
        public FootfallClient Client { get { return client_; } }

        /// <summary>The last error met by BeginFrame / EndFrame (they never throw), or null.</summary>
        public string LastError { get { return lastError_; } }

        /// <summary>First call of a frame: the newest answer is read and a new pose frame begun.
        /// Later calls of the same frame do nothing.</summary>
        public void BeginFrame(long frameNumber)
        {
            if (frameNumber == frame_) return;
            if (!submitted_ && session_.PoseCharacterCount > 0) Flush(0); // an EndFrame was missed
            frame_ = frameNumber;
            submitted_ = false;
            try { session_.Latest(); }
            catch (FootfallException e) { lastError_ = e.Message; }
            session_.BeginFrame();
        }

        double lastTime_;

        /// <summary>First call after the poses of frame `frameNumber`: submits them (never blocks).</summary>
        public void EndFrame(long frameNumber, double timeS)
        {
            if (frameNumber != frame_ || submitted_) return;
            Flush(timeS);
        }

        void Flush(double timeS)
        {
            submitted_ = true;
            if (session_.PoseCharacterCount == 0) return;
            if (timeS == 0) timeS = lastTime_;
            lastTime_ = timeS;
            try { session_.Submit(timeS); }
            catch (FootfallException e) { lastError_ = e.Message; }
        }

        /// <summary>Foot `k` of character `characterId` in the newest answer, its weights scaled
        /// by `weight`. False (and a zero-weight target) when the character has no answer yet,
        /// its own error (CharacterError), or fewer feet.</summary>
        public bool TryGetFoot(ulong characterId, int k, float weight, out FootTarget target)
        {
            target = default(FootTarget);
            int index;
            if (!session_.TryFind(characterId, out index)) return false;
            CharacterCorrection c = session_.Characters[index];
            if (c.has_error != 0 || k < 0 || k >= c.foot_count) return false;
            long at = c.first_foot + k;
            if (at >= session_.Feet.Length) return false;
            FootCorrection f = session_.Feet[at];
            target.position = f.ik_position;
            target.rotation = f.ik_rotation;
            target.positionWeight = Clamp01(f.position_weight) * Clamp01(weight);
            target.rotationWeight = Clamp01(f.rotation_weight) * Clamp01(weight);
            target.grounded = f.grounded != 0;
            target.locked = f.locked != 0;
            return true;
        }

        /// <summary>The pelvis (Unity: bodyPosition) displacement of `characterId`, scaled by
        /// `weight` (already faded while the server is away); zero when there is none.</summary>
        public bool TryGetPelvis(ulong characterId, float weight, out Vec3 offset)
        {
            offset = default(Vec3);
            int index;
            if (!session_.TryFind(characterId, out index)) return false;
            CharacterCorrection c = session_.Characters[index];
            if (c.has_error != 0) return false;
            float w = Clamp01(weight);
            offset = new Vec3(c.pelvis_offset.x * w, c.pelvis_offset.y * w, c.pelvis_offset.z * w);
            return true;
        }

        /// <summary>The error of `characterId` in the newest answer, or null (allocates the
        /// message; call it when TryGetFoot returned false).</summary>
        public string CharacterError(ulong characterId)
        {
            int index;
            return session_.TryFind(characterId, out index) ? session_.CharacterError(index) : null;
        }

        static float Clamp01(float v) { return v < 0 ? 0 : (v > 1 ? 1 : v); }

        public void Dispose()
        {
            session_.Dispose();
            if (client_ != null) client_.Dispose();
        }

        // ---- Sharing between components ----------------------------------------------------

        static readonly Dictionary<string, KeyValuePair<FootfallCharacters, int>> shared_ =
            new Dictionary<string, KeyValuePair<FootfallCharacters, int>>();

        /// <summary>The instance shared by every caller with the same address and level (one
        /// stream, one frame for all of them), opened on first use; pair with Release.</summary>
        public static FootfallCharacters Acquire(string address, string levelId, EngineFrame frame,
                                                 SolverSettings settings)
        {
            string key = address + "|" + levelId + "|" + (int)frame;
            lock (shared_)
            {
                KeyValuePair<FootfallCharacters, int> entry;
                if (shared_.TryGetValue(key, out entry))
                {
                    shared_[key] = new KeyValuePair<FootfallCharacters, int>(entry.Key, entry.Value + 1);
                    return entry.Key;
                }
                FootfallCharacters created = Open(address, levelId, frame, settings);
                shared_[key] = new KeyValuePair<FootfallCharacters, int>(created, 1);
                return created;
            }
        }

        /// <summary>Drops one Acquire; the last one closes the stream and the connection.</summary>
        public static void Release(FootfallCharacters characters)
        {
            lock (shared_)
            {
                string key = null;
                int count = 0;
                foreach (var pair in shared_)
                {
                    if (pair.Value.Key == characters) { key = pair.Key; count = pair.Value.Value; break; }
                }
                if (key == null) return;
                if (count > 1)
                {
                    shared_[key] = new KeyValuePair<FootfallCharacters, int>(characters, count - 1);
                }
                else
                {
                    shared_.Remove(key);
                    characters.Dispose();
                }
            }
        }
    }
}
