# headless_check.gd - run vmc_receiver.gd with no window and no project:
#   godot3-server --no-window -s examples/godot/headless_check.gd
# Env: VMC_PORT (39539), VMC_FRAMES (how many bundles, 60), VMC_TIMEOUT_S
# (20). Prints, per bundle, "FRAME bone=w,x,y,z ..." (local rotations in
# Godot's = mocapd's axes, w first as in pose_t), then "DONE bundles=N
# errors=E"; exits 1 when fewer than VMC_FRAMES bundles came.
extends SceneTree

var rx
var want = 60
var deadline = 0

func _init():
	var script = load(get_script().resource_path.get_base_dir() + "/vmc_receiver.gd")
	rx = script.new()
	var env = OS.get_environment("VMC_PORT")
	rx.port = int(env) if env != "" else 39539
	env = OS.get_environment("VMC_FRAMES")
	want = int(env) if env != "" else 60
	env = OS.get_environment("VMC_TIMEOUT_S")
	deadline = OS.get_ticks_msec() + 1000 * (int(env) if env != "" else 20)
	get_root().add_child(rx)
	rx.set_process(false)	# polled here, one bundle at a time, printed

func _idle(_delta):
	while rx.bundles < want and rx.poll(1) > 0:
		var line = "FRAME t=%f" % rx.time
		for name in rx.bones:
			var q = rx.bones[name]["rot"]
			line += " %s=%.7f,%.7f,%.7f,%.7f" % [name, q.w, q.x, q.y, q.z]
		print(line)
	if rx.bundles >= want or OS.get_ticks_msec() > deadline:
		print("DONE bundles=%d errors=%d" % [rx.bundles, rx.errors])
		quit(0 if rx.bundles >= want else 1)
	return false
