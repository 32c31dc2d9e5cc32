// FootfallSession: one correction stream (ff_session). Not UnityEngine-dependent.
//
// Once a frame:
//   session.BeginFrame();
//   int c = session.AddCharacter(id, rootPosition, rootRotation, rootVelocity);
//   session.AddFoot(leftAnkle, leftRotation); ...   (then SetToe / SetContact / SetHip ...)
//   session.Submit(timeS);                          // never blocks; latest wins
//   session.Latest();                               // never blocks: the newest answer
//   int i; if (session.TryFind(id, out i)) { CharacterCorrection cc = session.Characters[i]; ... }
//
// No garbage per frame: the pose and answer arrays are the session's own, reused every frame
// and grown only when a frame has more characters or feet than any before; settings and
// overrides live in unmanaged blocks allocated once. Only an error's message allocates.
// When the server is away, Latest keeps the last answer with weights fading to 0 over
// fade_time (CorrectionInfo.weight_scale), then none: the animation as it is, never a stall.
// Thread-safety: Submit/Latest may run on the game thread while the stream runs in the
// background; do not call one session's frame methods from two threads at once.
using System;
using System.Collections.Generic;
using System.Runtime.InteropServices;

namespace Footfall
{
    /// <summary>Owns an ff_session*; ff_session_close on release (also from the finalizer).</summary>
    public sealed class SessionHandle : SafeHandle
    {
        public SessionHandle() : base(IntPtr.Zero, true) { }
        public SessionHandle(IntPtr handle) : base(IntPtr.Zero, true) { SetHandle(handle); }
        public override bool IsInvalid { get { return handle == IntPtr.Zero; } }
        protected override bool ReleaseHandle()
        {
            Native.ff_session_close(handle);
            return true;
        }
    }

    public sealed unsafe class FootfallSession : IDisposable
    {
        static readonly int SettingsSize = sizeof(SolverSettings);

        readonly SessionHandle handle_;
        readonly EngineFrame frame_;

        // The frame being built.
        CharacterPose[] poses_ = new CharacterPose[4];
        FootPose[] feet_ = new FootPose[8];
        int poseCount_, footCount_;
        FrameHeader header_;
        IntPtr settings_;      // unmanaged ff_solver_settings, sent with the next frame
        bool settingsPending_;
        IntPtr[] overrides_ = new IntPtr[0]; // per character index, allocated on first use
        IntPtr levelId_;

        // The newest answer.
        CorrectionInfo info_;
        CharacterCorrection[] characters_ = new CharacterCorrection[4];
        FootCorrection[] answerFeet_ = new FootCorrection[8];
        readonly Dictionary<ulong, int> index_ = new Dictionary<ulong, int>();
        byte[] errorBuffer_ = new byte[512];

        internal FootfallSession(SessionHandle handle, EngineFrame frame)
        {
            handle_ = handle;
            frame_ = frame;
            settings_ = Marshal.AllocHGlobal(SettingsSize);
        }

        ~FootfallSession() { FreeUnmanaged(); }

        public void Dispose()
        {
            handle_.Dispose();
            FreeUnmanaged();
            GC.SuppressFinalize(this);
        }

        void FreeUnmanaged()
        {
            if (settings_ != IntPtr.Zero) { Marshal.FreeHGlobal(settings_); settings_ = IntPtr.Zero; }
            for (int i = 0; i < overrides_.Length; ++i)
            {
                if (overrides_[i] != IntPtr.Zero) { Marshal.FreeHGlobal(overrides_[i]); overrides_[i] = IntPtr.Zero; }
            }
            if (levelId_ != IntPtr.Zero) { Marshal.FreeHGlobal(levelId_); levelId_ = IntPtr.Zero; }
        }

        IntPtr Raw
        {
            get
            {
                if (handle_.IsClosed) throw new ObjectDisposedException("FootfallSession");
                return handle_.DangerousGetHandle();
            }
        }

        /// <summary>The frame of poses in and corrections out (SessionOptions.Frame).</summary>
        public EngineFrame Frame { get { return frame_; } }

        // ---- Settings ---------------------------------------------------------------------

        /// <summary>Sticky settings, sent with the next submitted frame and kept from then on (on
        /// top of earlier ones). A value the server refuses comes back as that frame's error
        /// (InvalidArgument, naming the field) and is dropped.</summary>
        public void SetSettings(SolverSettings settings)
        {
            *(SolverSettings*)settings_ = settings; // a copy, no boxing
            settingsPending_ = settings.set_fields != 0;
        }

        /// <summary>Level of the frames from now on (null or "": the session's). Allocates only
        /// here, not per frame.</summary>
        public void SetLevel(string levelId)
        {
            if (levelId_ != IntPtr.Zero) Marshal.FreeHGlobal(levelId_);
            levelId_ = string.IsNullOrEmpty(levelId) ? IntPtr.Zero : Native.AllocUtf8(levelId);
        }

        // ---- Building a frame -------------------------------------------------------------

        /// <summary>Starts a new frame: no characters yet (the arrays are kept).</summary>
        public void BeginFrame()
        {
            poseCount_ = 0;
            footCount_ = 0;
        }

        public int PoseCharacterCount { get { return poseCount_; } }
        public int PoseFootCount { get { return footCount_; } }

        /// <summary>Adds a character (root: capsule bottom center, world, the session's frame);
        /// its feet are the AddFoot calls that follow. Returns its index in the frame.</summary>
        public int AddCharacter(ulong characterId, Vec3 rootPosition, Quat rootRotation, Vec3 rootVelocity)
        {
            if (poseCount_ == poses_.Length) Array.Resize(ref poses_, poses_.Length * 2);
            CharacterPose c;
            c.character_id = characterId;
            c.root_position = rootPosition;
            c.root_rotation = rootRotation;
            c.root_velocity = rootVelocity;
            c.foot_count = 0;
            c.settings = IntPtr.Zero;
            poses_[poseCount_] = c;
            return poseCount_++;
        }

        /// <summary>Adds a foot to the last character: the animated ankle IK goal (Unity:
        /// GetIKPosition / GetIKRotation). Returns its index in the frame's foot array.</summary>
        public int AddFoot(Vec3 anklePosition, Quat ankleRotation)
        {
            if (poseCount_ == 0) throw new InvalidOperationException("AddFoot before AddCharacter");
            if (footCount_ == feet_.Length) Array.Resize(ref feet_, feet_.Length * 2);
            feet_[footCount_] = new FootPose { ankle_position = anklePosition, ankle_rotation = ankleRotation };
            poses_[poseCount_ - 1].foot_count++;
            return footCount_++;
        }

        /// <summary>The animated toe-base joint of foot `foot` (needed by the toes algorithm).</summary>
        public void SetToe(int foot, Vec3 toePosition)
        {
            feet_[foot].toe_position = toePosition;
            feet_[foot].has_toe_position = 1;
        }

        /// <summary>The animation's contact curve 0..1 (seed: LeftFootIK / RightFootIK); unset,
        /// the server derives contact from the foot's height and speed.</summary>
        public void SetContact(int foot, float contactWeight)
        {
            feet_[foot].contact_weight = contactWeight;
            feet_[foot].has_contact_weight = 1;
        }

        /// <summary>The animated hip joint of this leg (exact pelvis and reach).</summary>
        public void SetHip(int foot, Vec3 hipPosition)
        {
            feet_[foot].hip_position = hipPosition;
            feet_[foot].has_hip_position = 1;
        }

        /// <summary>Thigh + shin of this leg, meters in every frame.</summary>
        public void SetLegLength(int foot, float legLengthM)
        {
            feet_[foot].leg_length_m = legLengthM;
            feet_[foot].has_leg_length = 1;
        }

        /// <summary>A settings override for character `character` of this frame only (on top
        /// of the stream's). A frame with an override is sent in the nested form.</summary>
        public void SetCharacterOverride(int character, SolverSettings settings)
        {
            if (character < 0 || character >= poseCount_) throw new ArgumentOutOfRangeException("character");
            if (character >= overrides_.Length) Array.Resize(ref overrides_, Math.Max(character + 1, overrides_.Length * 2));
            if (overrides_[character] == IntPtr.Zero) overrides_[character] = Marshal.AllocHGlobal(SettingsSize);
            *(SolverSettings*)overrides_[character] = settings;
            poses_[character].settings = overrides_[character];
        }

        void FillHeader(double timeS, ulong frameId)
        {
            header_.level_id = levelId_;
            header_.frame_id = frameId;
            header_.time_s = timeS;
            header_.settings = settingsPending_ ? settings_ : IntPtr.Zero;
        }

        /// <summary>Hands the frame to the stream (latest wins); never blocks. timeS: the
        /// engine's clock, seconds (drives smoothing and blends). Returns the frame id used.</summary>
        public ulong Submit(double timeS, ulong frameId = 0)
        {
            FillHeader(timeS, frameId);
            ulong id;
            Status status = Native.ff_session_submit(Raw, ref header_, poses_, (UIntPtr)poseCount_, feet_,
                                                     (UIntPtr)footCount_, out id);
            if (status != Status.Ok) throw Error(status);
            settingsPending_ = false;
            return id;
        }

        // ---- Reading the answer -----------------------------------------------------------

        /// <summary>Copies the newest answer into Characters / Feet; never blocks. False when
        /// there is none yet (use the animation as it is).</summary>
        public bool Latest()
        {
            Status status = Native.ff_session_latest(Raw, out info_, characters_, (UIntPtr)characters_.Length,
                                                     answerFeet_, (UIntPtr)answerFeet_.Length);
            if (status != Status.Ok) throw Error(status);
            if (GrowAnswer())
            {
                status = Native.ff_session_latest(Raw, out info_, characters_, (UIntPtr)characters_.Length,
                                                  answerFeet_, (UIntPtr)answerFeet_.Length);
                if (status != Status.Ok) throw Error(status);
            }
            Reindex();
            return info_.available != 0;
        }

        /// <summary>Sends the frame and waits for its answer at most timeoutMs (tools, tests,
        /// a loading screen; not the game loop). Throws FootfallException on a timeout, when
        /// the server is away, or with the frame's error; per-character errors are values
        /// (CharacterCorrection.has_error, CharacterError).</summary>
        public void Correct(double timeS, int timeoutMs, ulong frameId = 0)
        {
            for (int attempt = 0; attempt < 2; ++attempt)
            {
                FillHeader(timeS, frameId);
                Status status = Native.ff_session_correct(Raw, ref header_, poses_, (UIntPtr)poseCount_, feet_,
                    (UIntPtr)footCount_, timeoutMs, out info_, characters_, (UIntPtr)characters_.Length,
                    answerFeet_, (UIntPtr)answerFeet_.Length);
                if (status != Status.Ok)
                {
                    settingsPending_ = false; // refused settings are dropped by the session
                    index_.Clear();
                    throw Error(status);
                }
                settingsPending_ = false;
                if (!GrowAnswer()) break;
            }
            Reindex();
        }

        bool GrowAnswer()
        {
            bool grown = false;
            int characters = (int)info_.character_count, feet = (int)info_.foot_count;
            if (characters > characters_.Length) { characters_ = new CharacterCorrection[characters]; grown = true; }
            if (feet > answerFeet_.Length) { answerFeet_ = new FootCorrection[feet]; grown = true; }
            return grown;
        }

        void Reindex()
        {
            index_.Clear();
            int n = Math.Min((int)info_.character_count, characters_.Length);
            for (int i = 0; i < n; ++i) index_[characters_[i].character_id] = i;
        }

        /// <summary>About the newest answer: available, weight_scale (fading while the server
        /// is away), connected, frame_error.</summary>
        public CorrectionInfo Info { get { return info_; } }
        /// <summary>The answer's characters, [0, CharacterCount). Reused: read, do not keep.</summary>
        public CharacterCorrection[] Characters { get { return characters_; } }
        public int CharacterCount { get { return Math.Min((int)info_.character_count, characters_.Length); } }
        /// <summary>The answer's feet; character i's are [first_foot, first_foot + foot_count).</summary>
        public FootCorrection[] Feet { get { return answerFeet_; } }

        /// <summary>Index in Characters of the character with this id in the newest answer.</summary>
        public bool TryFind(ulong characterId, out int index) { return index_.TryGetValue(characterId, out index); }

        /// <summary>Why character `index` of the newest answer was not solved; null when it was.</summary>
        public string CharacterError(int index)
        {
            if (index < 0 || index >= CharacterCount || characters_[index].has_error == 0) return null;
            int n = (int)Native.ff_session_character_error(Raw, (UIntPtr)index, errorBuffer_,
                                                           (UIntPtr)errorBuffer_.Length);
            if (n >= errorBuffer_.Length)
            {
                errorBuffer_ = new byte[n + 1];
                n = (int)Native.ff_session_character_error(Raw, (UIntPtr)index, errorBuffer_,
                                                           (UIntPtr)errorBuffer_.Length);
            }
            return System.Text.Encoding.UTF8.GetString(errorBuffer_, 0, n);
        }

        /// <summary>Throws a FootfallException (InvalidArgument) when character `index` of the
        /// newest answer has an error.</summary>
        public void ThrowIfCharacterError(int index)
        {
            string error = CharacterError(index);
            if (error != null) throw new FootfallException(Status.InvalidArgument, error);
        }

        /// <summary>The message of the whole frame's error (Info.frame_error), or of the last
        /// failed call.</summary>
        public string ErrorMessage { get { return Native.Utf8(Native.ff_session_error_message(Raw)); } }

        public SessionStats Stats()
        {
            SessionStats stats;
            Status status = Native.ff_session_get_stats(Raw, out stats);
            if (status != Status.Ok) throw Error(status);
            return stats;
        }

        FootfallException Error(Status status) { return new FootfallException(status, ErrorMessage); }
    }
}
