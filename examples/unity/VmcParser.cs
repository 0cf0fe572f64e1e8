// VmcParser.cs - decodes mocap-vmc's VMC bundles (OSC 1.0 over UDP) into
// bone rotations. Plain C#, no UnityEngine: MocapVmcReceiver.cs uses it in
// Unity, and tests/examples/test_examples.sh compiles it with Mono's mcs
// and runs it (VmcCheck.cs) against a real mocap-vmc.
//
// VMC is in Unity's axes already (left-handed, y up, the avatar facing
// +z): rotations are (x, y, z, w) as Unity's Quaternion takes them.
using System;
using System.Collections.Generic;
using System.Text;

namespace Mocapd
{
    public struct VmcBone
    {
        public float px, py, pz;      // local position (Hips: world), metres
        public float qx, qy, qz, qw;  // local rotation
    }

    public class VmcFrame
    {
        public float Time;            // /VMC/Ext/T, seconds
        public bool Ok;               // /VMC/Ext/OK 1
        public readonly Dictionary<string, VmcBone> Bones = new Dictionary<string, VmcBone>();
    }

    public static class VmcParser
    {
        // Decode one datagram into frame (cleared first). False when it
        // is not well-formed OSC.
        public static bool Parse(byte[] d, int length, VmcFrame frame)
        {
            frame.Bones.Clear();
            frame.Ok = false;
            try
            {
                return Element(d, 0, length, frame);
            }
            catch (ArgumentException) { return false; }
            catch (IndexOutOfRangeException) { return false; }
        }

        static bool Element(byte[] d, int at, int end, VmcFrame f)
        {
            int i = at;
            string head = Str(d, ref i, end);
            if (head != "#bundle")
                return Message(d, at, end, f);
            i += 8;  // time tag
            while (i < end)
            {
                int n = I32(d, i);
                if (n <= 0 || i + 4 + n > end)
                    return false;
                if (!Element(d, i + 4, i + 4 + n, f))
                    return false;
                i += 4 + n;
            }
            return i == end;
        }

        static bool Message(byte[] d, int at, int end, VmcFrame f)
        {
            int i = at;
            string addr = Str(d, ref i, end);
            string tags = Str(d, ref i, end);
            if (tags.Length == 0 || tags[0] != ',')
                return false;
            var args = new List<object>();
            foreach (char c in tags.Substring(1))
            {
                if (c == 'f') { args.Add(F32(d, i)); i += 4; }
                else if (c == 'i') { args.Add(I32(d, i)); i += 4; }
                else if (c == 's') { args.Add(Str(d, ref i, end)); }
                else return false;
            }
            if (i > end)
                return false;
            if (addr == "/VMC/Ext/OK" && args.Count >= 1)
                f.Ok = (int)args[0] == 1;
            else if (addr == "/VMC/Ext/T" && args.Count == 1)
                f.Time = (float)args[0];
            else if (addr == "/VMC/Ext/Bone/Pos" && args.Count == 8)
                f.Bones[(string)args[0]] = new VmcBone
                {
                    px = (float)args[1], py = (float)args[2], pz = (float)args[3],
                    qx = (float)args[4], qy = (float)args[5], qz = (float)args[6], qw = (float)args[7],
                };
            return true;
        }

        static string Str(byte[] d, ref int i, int end)
        {
            int e = i;
            while (e < end && d[e] != 0) e++;
            if (e >= end) throw new ArgumentException("unterminated OSC string");
            string s = Encoding.ASCII.GetString(d, i, e - i);
            i += ((e - i) + 4) & ~3;
            return s;
        }

        static int I32(byte[] d, int i)
        {
            return (d[i] << 24) | (d[i + 1] << 16) | (d[i + 2] << 8) | d[i + 3];
        }

        static float F32(byte[] d, int i)
        {
            byte[] b = { d[i + 3], d[i + 2], d[i + 1], d[i] };
            if (!BitConverter.IsLittleEndian) Array.Reverse(b);
            return BitConverter.ToSingle(b, 0);
        }
    }
}
