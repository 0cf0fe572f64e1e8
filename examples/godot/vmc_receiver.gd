# vmc_receiver.gd - Godot 3: receive mocap-vmc's VMC bundles (OSC over UDP)
# and pose a Skeleton with them. Attach to a Node, set `skeleton_path` to a
# Skeleton whose bones are named as Unity's HumanBodyBones (Hips, Spine,
# LeftUpperArm, ...) in a T-pose facing +z, or leave it empty and read
# `bones` (name -> {"rot": Quat, "pos": Vector3}, Godot axes) yourself.
#
# Axes: VMC is Unity's (left-handed, the avatar facing +z); Godot is
# right-handed, y up, and mocapd's world frame is Godot's as it is: a VMC
# position (x, y, z) is Vector3(-x, y, z) and a rotation (x, y, z, w) is
# Quat(x, -y, -z, w) (docs/lcm.md, "Engine axes").
extends Node

export var port = 39539
export var skeleton_path = NodePath()

var bones = {}          # name -> {"rot": Quat, "pos": Vector3}
var time = 0.0          # /VMC/Ext/T of the last bundle
var bundles = 0         # bundles decoded
var errors = 0          # datagrams that did not decode
var _udp = PacketPeerUDP.new()
var _skeleton = null

func _ready():
	if _udp.listen(port, "127.0.0.1") != OK:
		push_error("vmc_receiver: cannot listen on port %d" % port)
	if skeleton_path != NodePath():
		_skeleton = get_node(skeleton_path)

func _process(_delta):
	poll()

# Read the datagrams waiting (at most max_bundles of them, -1: all);
# returns how many bundles were decoded.
func poll(max_bundles = -1):
	var n = 0
	while _udp.get_available_packet_count() > 0 and (max_bundles < 0 or n < max_bundles):
		var p = _udp.get_packet()
		if _bundle(p, 0, p.size()):
			bundles += 1
			n += 1
			_apply()
		else:
			errors += 1
	return n

# --- OSC 1.0: big-endian, 4-byte aligned strings ---
func _str(p, at):
	var end = at
	while end < p.size() and p[end] != 0:
		end += 1
	var s = p.subarray(at, end - 1).get_string_from_ascii() if end > at else ""
	return [s, (end + 4) & ~3]

func _u32(p, at):
	return (p[at] << 24) | (p[at + 1] << 16) | (p[at + 2] << 8) | p[at + 3]

func _f32(p, at):
	var b = StreamPeerBuffer.new()
	b.big_endian = true
	b.data_array = p.subarray(at, at + 3)
	return b.get_float()

func _bundle(p, at, end):
	var h = _str(p, at)
	if h[0] != "#bundle":
		return _message(p, at, end)
	var i = h[1] + 8          # the time tag
	while i + 4 <= end:
		var size = _u32(p, i)
		if size <= 0 or i + 4 + size > end:
			return false
		if not _bundle(p, i + 4, i + 4 + size):
			return false
		i += 4 + size
	return i == end

func _message(p, at, end):
	var a = _str(p, at)
	var t = _str(p, a[1])
	if t[0].substr(0, 1) != ",":
		return false
	var args = []
	var i = t[1]
	for c in t[0].substr(1):
		if c == "f":
			args.append(_f32(p, i)); i += 4
		elif c == "i":
			args.append(_u32(p, i)); i += 4
		elif c == "s":
			var s = _str(p, i); args.append(s[0]); i = s[1]
		else:
			return false
	if i > end:
		return false
	if a[0] == "/VMC/Ext/T":
		time = args[0]
	elif a[0] == "/VMC/Ext/Bone/Pos" and args.size() == 8:
		bones[args[0]] = {
			"pos": Vector3(-args[1], args[2], args[3]),
			"rot": Quat(args[4], -args[5], -args[6], args[7]),
		}
	return true

func _apply():
	if _skeleton == null:
		return
	for name in bones:
		var i = _skeleton.find_bone(name)
		if i >= 0:
			_skeleton.set_bone_pose(i, Transform(Basis(bones[name]["rot"]), Vector3()))
