// Inspector of FootfallLevel: the collected triangles per layer and an "Upload now" button,
// so a level can be checked against a running server without entering Play mode.
using UnityEditor;
using UnityEngine;

namespace Footfall.Unity.Editor
{
    [CustomEditor(typeof(FootfallLevel))]
    public class FootfallLevelEditor : UnityEditor.Editor
    {
        public override void OnInspectorGUI()
        {
            DrawDefaultInspector();
            var level = (FootfallLevel)target;
            EditorGUILayout.Space();
            EditorGUILayout.LabelField("Triangles collected", level.Collect().TriangleCount.ToString());
            if (level.Uploaded)
                EditorGUILayout.LabelField("Uploaded", level.Info.LevelId + " v" + level.Info.version + ", " +
                                                       level.Info.triangle_count + " triangles");
            if (GUILayout.Button("Upload now"))
            {
                try
                {
                    LevelInfo info = level.Upload();
                    Debug.Log("footfall: " + info.LevelId + " uploaded, " + info.triangle_count + " triangles");
                }
                catch (FootfallException e)
                {
                    EditorUtility.DisplayDialog("footfall", e.Message, "OK");
                }
            }
        }
    }
}
