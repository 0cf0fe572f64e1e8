// MocapVmcReceiver.cs - Unity: a humanoid avatar driven by mocap-vmc.
//
// Steps (docs/lcm.md, "Engines"): copy this file and VmcParser.cs into
// Assets/, add the component to a GameObject, drag your humanoid's
// Animator onto `avatar` (its rig set to Humanoid; the avatar must stand
// in a T-pose when play starts: the component records each bone's T-pose
// rotation then), press Play, and run on the mocapd machine
//     mocap-vmc --to <this PC's address>:39539
// (UDP 39539 allowed through the PC's firewall). A VMC receiver such as
// EVMC4U works the same way with mocap-vmc and needs no code.
//
// VMC's rotations are each bone's local rotation in a T-pose whose bone
// frames are the world's (mocapd's convention, docs/lcm.md "Poses"); a
// Unity rig's own bone frames differ, so this composes world rotations:
// bone.rotation = root.rotation * G * restWorld, with G the product of the
// VMC local rotations from Hips down and restWorld the bone's T-pose
// rotation relative to the root.
using System.Collections.Generic;
using System.Net;
using System.Net.Sockets;
using UnityEngine;

namespace Mocapd
{
    public class MocapVmcReceiver : MonoBehaviour
    {
        public Animator avatar;
        public int port = 39539;
        public bool moveHips = true;

        static readonly (string bone, string parent)[] Tree =
        {
            ("Hips", null), ("Spine", "Hips"), ("Chest", "Spine"), ("Neck", "Chest"), ("Head", "Neck"),
            ("LeftUpperArm", "Chest"), ("LeftLowerArm", "LeftUpperArm"), ("LeftHand", "LeftLowerArm"),
            ("RightUpperArm", "Chest"), ("RightLowerArm", "RightUpperArm"), ("RightHand", "RightLowerArm"),
            ("LeftUpperLeg", "Hips"), ("LeftLowerLeg", "LeftUpperLeg"), ("LeftFoot", "LeftLowerLeg"),
            ("RightUpperLeg", "Hips"), ("RightLowerLeg", "RightUpperLeg"), ("RightFoot", "RightLowerLeg"),
        };

        UdpClient udp;
        readonly VmcFrame frame = new VmcFrame();
        readonly Dictionary<string, Transform> bones = new Dictionary<string, Transform>();
        readonly Dictionary<string, Quaternion> restWorld = new Dictionary<string, Quaternion>();
        readonly Dictionary<string, Quaternion> global = new Dictionary<string, Quaternion>();

        void Start()
        {
            foreach (var (name, _) in Tree)
            {
                var id = (HumanBodyBones)System.Enum.Parse(typeof(HumanBodyBones), name);
                Transform t = avatar.GetBoneTransform(id);
                if (t == null) continue;
                bones[name] = t;
                restWorld[name] = Quaternion.Inverse(avatar.transform.rotation) * t.rotation;
            }
            udp = new UdpClient(port);
        }

        void Update()
        {
            IPEndPoint from = null;
            bool got = false;
            while (udp.Available > 0)
            {
                byte[] d = udp.Receive(ref from);
                got |= VmcParser.Parse(d, d.Length, frame);   // the newest wins
            }
            if (!got) return;
            global.Clear();
            foreach (var (name, parent) in Tree)
            {
                if (!frame.Bones.TryGetValue(name, out VmcBone b)) continue;
                var local = new Quaternion(b.qx, b.qy, b.qz, b.qw);
                // the nearest ancestor sent (Kinect v1 sends no Neck)
                string p = parent;
                while (p != null && !global.ContainsKey(p)) p = ParentOf(p);
                Quaternion g = p != null ? global[p] * local : local;
                global[name] = g;
                if (!bones.TryGetValue(name, out Transform t)) continue;
                t.rotation = avatar.transform.rotation * g * restWorld[name];
                if (name == "Hips" && moveHips)
                    t.position = avatar.transform.TransformPoint(new Vector3(b.px, b.py, b.pz));
            }
        }

        static string ParentOf(string bone)
        {
            foreach (var (name, parent) in Tree)
                if (name == bone) return parent;
            return null;
        }

        void OnDestroy()
        {
            udp?.Close();
        }
    }
}
