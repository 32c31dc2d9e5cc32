// The seed's fake stairs (IV-A), built in code: visual steps on the "FootfallSteps" layer
// (what the feet stand on) and a ramp on "FootfallRamp" (what the body and the capsule
// follow). Add this to an empty GameObject with a FootfallLevel; give the character's
// FootfallFootIK ikLayers = Default + FootfallSteps and bodyLayers = Default + FootfallRamp
// (create the two layers in Project Settings > Tags and Layers first).
using UnityEngine;

namespace Footfall.Unity.Samples
{
    public class FakeStairsScene : MonoBehaviour
    {
        public int steps = 6;
        public float rise = 0.18f;  // meters per step
        public float run = 0.28f;   // meters per step
        public float width = 1.5f;

        void Awake()
        {
            int stepsLayer = LayerMask.NameToLayer("FootfallSteps");
            int rampLayer = LayerMask.NameToLayer("FootfallRamp");
            if (stepsLayer < 0 || rampLayer < 0)
            {
                Debug.LogError("footfall sample: create the layers FootfallSteps and FootfallRamp", this);
                return;
            }
            for (int i = 0; i < steps; ++i)
            {
                var step = GameObject.CreatePrimitive(PrimitiveType.Cube);
                step.name = "Step " + i;
                step.layer = stepsLayer;
                step.transform.SetParent(transform, false);
                step.transform.localScale = new Vector3(width, rise * (i + 1), run);
                step.transform.localPosition = new Vector3(0, rise * (i + 1) / 2, run * (i + 0.5f));
            }
            var ramp = GameObject.CreatePrimitive(PrimitiveType.Cube);
            ramp.name = "Ramp";
            ramp.layer = rampLayer;
            ramp.transform.SetParent(transform, false);
            float length = Mathf.Sqrt(Mathf.Pow(steps * rise, 2) + Mathf.Pow(steps * run, 2));
            ramp.transform.localScale = new Vector3(width, 0.02f, length);
            ramp.transform.localRotation = Quaternion.Euler(-Mathf.Atan2(steps * rise, steps * run) * Mathf.Rad2Deg, 0, 0);
            ramp.transform.localPosition = new Vector3(0, steps * rise / 2, steps * run / 2);
            ramp.GetComponent<Renderer>().enabled = false; // physical, not visual
        }
    }
}
