// FootfallFootIK: foot placement for a humanoid Animator through a footfall server, in
// OnAnimatorIK, as the seed does it locally (III: ankle and toes algorithms, curve weights).
// Thin over FootfallCharacters (tested under mono): every component with the same server and
// level shares one stream, so all characters of a frame travel in one message.
//
// Each frame, in OnAnimatorIK: read GetIKPosition/GetIKRotation of both feet (and the toes),
// the optional contact curves (LeftFootIK / RightFootIK), add them to the frame; apply the
// newest answer (SetIKPosition/Rotation + weights, bodyPosition += pelvis offset). LateUpdate
// submits the frame. Positions in Unity's frame (FF_FRAME_UNITY: meters, +Y up, left-handed).
// When the server is away the weights fade to 0 within fadeTime: the animation plays as is.
// Needs "IK Pass" ticked on the Animator Controller's layer.
using UnityEngine;

namespace Footfall.Unity
{
    [RequireComponent(typeof(Animator))]
    [AddComponentMenu("Footfall/Footfall Foot IK")]
    public class FootfallFootIK : MonoBehaviour
    {
        [Header("Server")]
        [Tooltip("host:port of footfall-server (or unix:/path)")]
        public string serverAddress = "127.0.0.1:50051";
        [Tooltip("The level the feet stand on (FootfallLevel.levelId)")]
        public string levelId = "unity";
        [Tooltip("Fade to the animation over this many ms when the server is away")]
        public int fadeTimeMs = 300;

        [Header("Solver (sticky for the stream these components share)")]
        public Algorithm algorithm = Algorithm.Toes;
        [Tooltip("Ankle joint above the sole, meters")]
        [Range(0f, 0.5f)] public float footHeight = 0.08f;
        [Tooltip("Toe-base joint above the sole, meters")]
        [Range(0f, 0.5f)] public float toeHeight = 0.03f;
        [Tooltip("Unity layers the foot rays see (fake stairs: the steps)")]
        public LayerMask ikLayers = ~0;
        [Tooltip("Unity layers the body probe sees (fake stairs: the ramp)")]
        public LayerMask bodyLayers = ~0;
        public bool footLock = true;
        public bool pelvis = true;
        [Tooltip("Critically damped smoothing, hertz (0 = off)")]
        public float smoothingHz = 20f;
        [Tooltip("Maps Unity layers to footfall layers; the FootfallLevel that uploads the level (none: identity)")]
        public FootfallLevel level;

        [Header("Animation")]
        [Tooltip("Send the toe bases (needed by the toes algorithm)")]
        public bool useToes = true;
        [Tooltip("Animator float parameters driven by contact curves; empty or missing: derived by the server")]
        public string leftFootCurve = "LeftFootIK";
        public string rightFootCurve = "RightFootIK";
        [Range(0f, 1f)] public float weight = 1f;
        [Tooltip("Lower the body (bodyPosition) by the pelvis offset")]
        public bool applyPelvis = true;
        [Tooltip("0: this object's instance id")]
        public long characterId;

        Animator animator_;
        FootfallCharacters characters_;
        ulong id_;
        int leftCurve_ = -1, rightCurve_ = -1; // parameter hashes, -1 when absent
        Vector3 lastRoot_;
        int lastPoseFrame_ = -1;
        bool toeOffsetsKnown_;
        Vector3 leftToeInGoal_, rightToeInGoal_; // toe base in the goal's frame (rig constant)
        float leftLeg_, rightLeg_;               // hip-knee-ankle length, meters (0: unknown)
        string reportedError_;

        public FootfallCharacters Characters { get { return characters_; } }

        /// <summary>The Inspector's solver settings as SolverSettings (every other setting is
        /// reachable through Characters.Session.SetSettings).</summary>
        public SolverSettings Settings()
        {
            var s = new SolverSettings();
            s.Algorithm = algorithm;
            s.FootHeightM = footHeight;
            s.ToeHeightM = toeHeight;
            s.IkLayerMask = level != null ? level.MapMask(ikLayers.value) : (uint)ikLayers.value;
            s.BodyLayerMask = level != null ? level.MapMask(bodyLayers.value) : (uint)bodyLayers.value;
            s.FootLock = footLock;
            s.Pelvis = pelvis;
            s.SmoothingHz = smoothingHz;
            return s;
        }

        void OnEnable()
        {
            animator_ = GetComponent<Animator>();
            id_ = characterId != 0 ? (ulong)characterId : (ulong)(uint)GetInstanceID();
            leftCurve_ = ParameterHash(leftFootCurve);
            rightCurve_ = ParameterHash(rightFootCurve);
            leftLeg_ = LegLength(HumanBodyBones.LeftUpperLeg, HumanBodyBones.LeftLowerLeg, HumanBodyBones.LeftFoot);
            rightLeg_ = LegLength(HumanBodyBones.RightUpperLeg, HumanBodyBones.RightLowerLeg, HumanBodyBones.RightFoot);
            lastRoot_ = transform.position;
            try
            {
                characters_ = FootfallCharacters.Acquire(serverAddress, levelId, EngineFrame.Unity, Settings());
            }
            catch (FootfallException e)
            {
                Debug.LogError("footfall: " + e.Message, this);
                enabled = false;
            }
        }

        void OnDisable()
        {
            if (characters_ != null) FootfallCharacters.Release(characters_);
            characters_ = null;
        }

        void OnValidate()
        {
            if (characters_ != null && Application.isPlaying) characters_.Session.SetSettings(Settings());
        }

        int ParameterHash(string name)
        {
            if (string.IsNullOrEmpty(name)) return -1;
            foreach (AnimatorControllerParameter p in animator_.parameters)
            {
                if (p.type == AnimatorControllerParameterType.Float && p.name == name) return p.nameHash;
            }
            return -1;
        }

        float LegLength(HumanBodyBones hip, HumanBodyBones knee, HumanBodyBones ankle)
        {
            Transform h = animator_.GetBoneTransform(hip), k = animator_.GetBoneTransform(knee),
                      a = animator_.GetBoneTransform(ankle);
            if (h == null || k == null || a == null) return 0f;
            return Vector3.Distance(h.position, k.position) + Vector3.Distance(k.position, a.position);
        }

        void OnAnimatorIK(int layerIndex)
        {
            if (characters_ == null) return;
            characters_.BeginFrame(Time.frameCount);
            FootfallSession session = characters_.Session;

            // The animated pose of this frame, read before any Set call below.
            Vector3 leftAnkle = animator_.GetIKPosition(AvatarIKGoal.LeftFoot);
            Quaternion leftRotation = animator_.GetIKRotation(AvatarIKGoal.LeftFoot);
            Vector3 rightAnkle = animator_.GetIKPosition(AvatarIKGoal.RightFoot);
            Quaternion rightRotation = animator_.GetIKRotation(AvatarIKGoal.RightFoot);
            if (useToes && !toeOffsetsKnown_) MeasureToes(leftRotation, rightRotation);

            // Once a frame, even with IK Pass on several layers (each calls OnAnimatorIK).
            if (lastPoseFrame_ != Time.frameCount)
            {
                lastPoseFrame_ = Time.frameCount;
                float dt = Time.deltaTime;
                Vector3 root = transform.position;
                Vector3 velocity = dt > 0f ? (root - lastRoot_) / dt : Vector3.zero;
                lastRoot_ = root;
                session.AddCharacter(id_, V(root), Q(transform.rotation), V(velocity));
                AddFoot(session, leftAnkle, leftRotation, leftToeInGoal_, leftCurve_, leftLeg_);
                AddFoot(session, rightAnkle, rightRotation, rightToeInGoal_, rightCurve_, rightLeg_);
            }

            // The newest answer (to an earlier frame's pose); no answer: weight 0, the animation.
            Apply(AvatarIKGoal.LeftFoot, 0);
            Apply(AvatarIKGoal.RightFoot, 1);
            Vec3 offset;
            if (applyPelvis && characters_.TryGetPelvis(id_, weight, out offset))
                animator_.bodyPosition += new Vector3(offset.x, offset.y, offset.z);
            ReportError();
        }

        void LateUpdate()
        {
            if (characters_ != null) characters_.EndFrame(Time.frameCount, Time.timeAsDouble);
        }

        void AddFoot(FootfallSession session, Vector3 ankle, Quaternion rotation, Vector3 toeInGoal, int curve,
                     float leg)
        {
            int foot = session.AddFoot(V(ankle), Q(rotation));
            if (useToes && toeOffsetsKnown_) session.SetToe(foot, V(ankle + rotation * toeInGoal));
            if (curve != -1) session.SetContact(foot, Mathf.Clamp01(animator_.GetFloat(curve)));
            if (leg > 0f) session.SetLegLength(foot, leg);
        }

        void Apply(AvatarIKGoal goal, int k)
        {
            FootTarget t;
            characters_.TryGetFoot(id_, k, weight, out t); // zero weights when there is none
            animator_.SetIKPositionWeight(goal, t.positionWeight);
            animator_.SetIKRotationWeight(goal, t.rotationWeight);
            if (t.positionWeight > 0f) animator_.SetIKPosition(goal, new Vector3(t.position.x, t.position.y, t.position.z));
            if (t.rotationWeight > 0f)
                animator_.SetIKRotation(goal, new Quaternion(t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w));
        }

        // The toe base in the foot goal's frame, from the bones (a constant of the rig).
        void MeasureToes(Quaternion leftGoal, Quaternion rightGoal)
        {
            Transform lf = animator_.GetBoneTransform(HumanBodyBones.LeftFoot);
            Transform lt = animator_.GetBoneTransform(HumanBodyBones.LeftToes);
            Transform rf = animator_.GetBoneTransform(HumanBodyBones.RightFoot);
            Transform rt = animator_.GetBoneTransform(HumanBodyBones.RightToes);
            if (lf == null || lt == null || rf == null || rt == null)
            {
                useToes = false; // no toe bones: the ankle algorithm
                return;
            }
            leftToeInGoal_ = Quaternion.Inverse(leftGoal) * (lt.position - lf.position);
            rightToeInGoal_ = Quaternion.Inverse(rightGoal) * (rt.position - rf.position);
            toeOffsetsKnown_ = true;
        }

        void ReportError()
        {
            string error = characters_.CharacterError(id_) ?? characters_.LastError;
            if (error != null && error != reportedError_) Debug.LogWarning("footfall: " + error, this);
            reportedError_ = error;
        }

        static Vec3 V(Vector3 v) { return new Vec3(v.x, v.y, v.z); }
        static Quat Q(Quaternion q) { return new Quat(q.x, q.y, q.z, q.w); }
    }
}
