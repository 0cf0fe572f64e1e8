// VmcCheck.cs - the Unity example's parser outside Unity (Mono): receive N
// VMC bundles on 127.0.0.1:PORT and print each as "FRAME t=T
// Bone=w,x,y,z ..." in mocapd's axes ((x, y, z, w) Unity -> (w, x, -y, -z))
// for tests/examples/match.py, then "DONE bundles=N errors=E".
//     mcs -out:vmccheck.exe VmcParser.cs VmcCheck.cs && mono vmccheck.exe PORT N
using System;
using System.Globalization;
using System.Net;
using System.Net.Sockets;
using System.Text;

namespace Mocapd
{
    public static class VmcCheck
    {
        public static int Main(string[] a)
        {
            int port = int.Parse(a[0]), want = int.Parse(a[1]), got = 0, errors = 0;
            var udp = new UdpClient(new IPEndPoint(IPAddress.Loopback, port));
            udp.Client.ReceiveTimeout = 20000;
            var f = new VmcFrame();
            var inv = CultureInfo.InvariantCulture;
            Console.WriteLine("vmccheck: listening on " + port);
            try
            {
                while (got < want)
                {
                    IPEndPoint from = null;
                    byte[] d = udp.Receive(ref from);
                    if (!VmcParser.Parse(d, d.Length, f) || !f.Ok) { errors++; continue; }
                    got++;
                    var sb = new StringBuilder("FRAME t=" + f.Time.ToString("R", inv));
                    foreach (var kv in f.Bones)
                        sb.Append(" " + kv.Key + "=" + string.Join(",",
                            kv.Value.qw.ToString("R", inv), kv.Value.qx.ToString("R", inv),
                            (-kv.Value.qy).ToString("R", inv), (-kv.Value.qz).ToString("R", inv)));
                    Console.WriteLine(sb.ToString());
                }
            }
            catch (SocketException) { }
            Console.WriteLine("DONE bundles=" + got + " errors=" + errors);
            return got >= want ? 0 : 1;
        }
    }
}
